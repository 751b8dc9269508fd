"""Training YOLOv3 / YOLOv3-tiny on a YOLO dataset (the paper's section 8.1; ROS-free).

``train(TrainConfig(...))`` runs epochs of Adam over the training split with augmentation
(data.Augment), shows a progress bar per epoch, measures AP at IoU 0.5 (mAP of the one class) on
the validation split after each epoch, keeps ``best.pt`` (highest validation mAP) and ``last.pt``
(the full training state), appends ``history.json`` and redraws ``curves.png`` (loss and mAP per
epoch, like the paper's figure 8).

Resuming: ``last.pt`` is rewritten at the end of every epoch and every ``checkpoint_minutes``
inside an epoch (and on SIGINT / SIGTERM), with the number of batches done; the batch order and
the augmentation draws are functions of (seed, epoch) only, so ``resume=True`` goes on at the next
batch as if never stopped: an interruption loses at most the batches since the last save.

The paper trained from the COCO-pretrained Darknet weights with learning rate 1e-4, batch 8
(YOLOv3) / 16 (tiny), for 1000 epochs; those are the defaults here (``pretrained`` takes the
official ``yolov3.weights`` / ``yolov3-tiny.weights``). Without pretrained weights a higher rate
with warm-up and cosine decay is the better choice (README: the shipped weights).
"""
import math
import os
import signal
import sys
import time
from dataclasses import asdict, dataclass, field, fields

import numpy as np
import torch
from orchard_plumbing import atomic_io
from orchard_plumbing.cpu import detect_cpu

from . import checkpoint as ckpt_io
from .data import Augment, YoloDataset, collate
from .detect import DetectorConfig
from .loss import YoloLoss
from .metrics import evaluate_detections
from .boxes import postprocess

BATCH_BY_MODEL = {"yolov3": 8, "yolov3-tiny": 16}   # the paper's section 8.1
OPTIMIZERS = ("adam", "adamw", "sgd")
PRECISIONS = ("auto", "fp32", "bf16")
SCHEDULES = ("constant", "cosine")


class TrainConfigError(ValueError):
    pass


@dataclass
class TrainConfig:
    """Training run; defaults are the paper's (section 8.1) where it gives one."""
    model: str = "yolov3-tiny"          # yolov3-tiny | yolov3 | a cfg path
    data: str = ""                      # dataset folder (make_dataset --out) or a .data / list file
    out: str = "runs/train"             # output folder: last.pt, best.pt, history.json, curves.png
    epochs: int = 1000                  # the paper's 1000
    batch_size: int = 0                 # 0 = the paper's: 16 for yolov3-tiny, 8 for yolov3
    lr: float = 1e-4                    # the paper's learning rate (from COCO weights)
    lr_schedule: str = "constant"       # constant (the paper) | cosine (to lr_final_ratio * lr)
    lr_final_ratio: float = 0.05        # cosine end point
    warmup_epochs: float = 0.0          # linear warm-up from 0 (Darknet's burn_in)
    optimizer: str = "adam"             # adam (PyTorch-YOLOv3's) | adamw | sgd (momentum 0.9)
    weight_decay: float = 5e-4          # Darknet's decay
    img_size: int = 416                 # the paper's 416x416 (section 5)
    pretrained: str = ""                # Darknet .weights of the same network (COCO, 80 classes) or a .pt
    pretrained_classes: int = 80        # class count of the pretrained .weights
    seed: int = 0
    threads: int = 2                    # torch intra-op threads
    workers: int = 0                    # DataLoader worker processes (0 = in the training process)
    val_conf_threshold: float = 0.01    # detections kept for the validation AP (PyTorch-YOLOv3's 0.01)
    val_every: int = 1                  # epochs between validations
    checkpoint_minutes: float = 10.0    # also save last.pt inside an epoch this often (0 = off)
    max_batches: int = 0                # stop each epoch after this many batches (0 = all; smoke tests)
    limit_train: int = 0                # use only the first N training / validation images (0 = all)
    limit_val: int = 0
    grad_clip: float = 10.0             # max gradient norm
    precision: str = "auto"             # fp32 | bf16 (autocast) | auto = bf16 where the CPU has AMX / AVX512-BF16
    progress: bool = True               # tqdm bar per epoch
    augment: Augment = field(default_factory=Augment)

    def resolved_batch(self):
        return self.batch_size or BATCH_BY_MODEL.get(os.path.basename(self.model).replace(".cfg", ""), 16)

    def validate(self):
        if not self.data:
            raise TrainConfigError("data: give the dataset folder (rosrun orchard_sim make_dataset --out DIR)")
        if self.epochs < 1:
            raise TrainConfigError("epochs = %r: must be >= 1" % self.epochs)
        if self.batch_size < 0:
            raise TrainConfigError("batch_size = %r: must be >= 0 (0 = the paper's)" % self.batch_size)
        if not 0 < self.lr < 1:
            raise TrainConfigError("lr = %r: must be in (0, 1)" % self.lr)
        if self.lr_schedule not in SCHEDULES:
            raise TrainConfigError("lr_schedule = %r: one of %s" % (self.lr_schedule, ", ".join(SCHEDULES)))
        if self.optimizer not in OPTIMIZERS:
            raise TrainConfigError("optimizer = %r: one of %s" % (self.optimizer, ", ".join(OPTIMIZERS)))
        if self.img_size % 32 or not 64 <= self.img_size <= 1024:
            raise TrainConfigError("img_size = %r: a multiple of 32 in [64, 1024]" % self.img_size)
        if self.warmup_epochs < 0 or not 0 < self.lr_final_ratio <= 1:
            raise TrainConfigError("warmup_epochs >= 0 and lr_final_ratio in (0, 1] needed")
        if self.precision not in PRECISIONS:
            raise TrainConfigError("precision = %r: one of %s" % (self.precision, ", ".join(PRECISIONS)))
        if not 0 <= self.val_conf_threshold < 1:
            raise TrainConfigError("val_conf_threshold = %r: in [0, 1)" % self.val_conf_threshold)
        return self

    def to_dict(self):
        return asdict(self)

    @classmethod
    def from_dict(cls, d):
        d = dict(d)
        aug = d.pop("augment", None)
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise TrainConfigError("unknown training key(s): %s" % ", ".join(sorted(unknown)))
        cfg = cls(**d)
        if aug is not None and not isinstance(aug, Augment):
            try:
                aug = Augment(**aug)
            except TypeError as exc:   # not a mapping, or a key Augment does not have
                raise TrainConfigError("augment: a mapping of Augment keys (%s)" % exc) from None
        if aug is not None:
            cfg.augment = aug
        return cfg


def use_bf16(cfg):
    return cfg.precision == "bf16" or (cfg.precision == "auto" and detect_cpu().has_bf16)


def lr_at(cfg, epoch_float):
    """Learning rate at a fractional epoch (warm-up, then constant or cosine)."""
    if cfg.warmup_epochs and epoch_float < cfg.warmup_epochs:
        return cfg.lr * max(epoch_float / cfg.warmup_epochs, 1e-3)
    if cfg.lr_schedule == "cosine":
        span = max(cfg.epochs - cfg.warmup_epochs, 1e-9)
        t = min(max((epoch_float - cfg.warmup_epochs) / span, 0.0), 1.0)
        return cfg.lr * (cfg.lr_final_ratio + (1 - cfg.lr_final_ratio) * 0.5 * (1 + math.cos(math.pi * t)))
    return cfg.lr


def make_optimizer(cfg, model):
    decay, no_decay = [], []
    for name, p in model.named_parameters():
        (no_decay if p.ndim <= 1 else decay).append(p)   # no decay on biases and batch norm
    groups = [dict(params=decay, weight_decay=cfg.weight_decay), dict(params=no_decay, weight_decay=0.0)]
    if cfg.optimizer == "sgd":
        return torch.optim.SGD(groups, lr=cfg.lr, momentum=0.9, nesterov=True)
    if cfg.optimizer == "adamw":
        return torch.optim.AdamW(groups, lr=cfg.lr, betas=(0.9, 0.999))
    return torch.optim.Adam(groups, lr=cfg.lr, betas=(0.9, 0.999))


def validate_model(model, dataset, conf_threshold, nms_threshold, batch_size=8, max_detections=100):
    """AP / P / R at IoU 0.5 (and the others) of a model on a dataset (no augmentation)."""
    was_training = model.training
    model.eval()
    dets, gts = [], []
    s = dataset.img_size
    with torch.inference_mode():
        for start in range(0, len(dataset), batch_size):
            idx = range(start, min(start + batch_size, len(dataset)))
            items = [dataset.load(i) for i in idx]
            x = torch.from_numpy(np.stack([im.transpose(2, 0, 1) for im, _ in items]).astype(np.float32) / 255.0)
            pred = model(x).numpy()
            for k, (_, lab) in enumerate(items):
                dets.append(postprocess(pred[k], conf_threshold, nms_threshold, max_detections))
                g = np.zeros((len(lab), 4))
                if len(lab):
                    g[:, 0] = (lab[:, 1] - lab[:, 3] / 2) * s
                    g[:, 1] = (lab[:, 2] - lab[:, 4] / 2) * s
                    g[:, 2] = (lab[:, 1] + lab[:, 3] / 2) * s
                    g[:, 3] = (lab[:, 2] + lab[:, 4] / 2) * s
                gts.append(g)
    model.train(was_training)
    return evaluate_detections(dets, gts, DetectorConfig.conf_threshold)


def plot_history(history, path, title="training"):
    """Loss and validation mAP per epoch (the paper's figure 8) as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ep = [h["epoch"] for h in history]
    fig, ax1 = plt.subplots(figsize=(8, 4.5), dpi=100)
    ax1.plot(ep, [h["loss"] for h in history], color="tab:red", label="training loss")
    ax1.set_xlabel("epoch")
    ax1.set_ylabel("loss", color="tab:red")
    ax2 = ax1.twinx()
    vm = [(h["epoch"], h["val_map50"]) for h in history if h.get("val_map50") is not None]
    if vm:
        ax2.plot([v[0] for v in vm], [100 * v[1] for v in vm], color="tab:blue", marker="o", ms=3,
                 label="validation mAP@0.5")
    ax2.set_ylabel("mAP@0.5 (%)", color="tab:blue")
    ax2.set_ylim(0, 100)
    ax1.set_title(title)
    fig.legend(loc="upper center", ncol=2, bbox_to_anchor=(0.5, 0.93), fontsize=8)
    fig.tight_layout()
    try:
        atomic_io.write_with(path, fig.savefig)
    finally:
        plt.close(fig)


def _rng_state():
    return dict(torch=torch.get_rng_state())


class _Stop:
    """SIGINT / SIGTERM -> save and stop after the current batch."""

    def __init__(self):
        self.requested = False
        self.old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self.old[sig] = signal.signal(sig, self._handler)
            except ValueError:   # not the main thread
                pass
        return self

    def _handler(self, signum, frame):
        self.requested = True

    def __exit__(self, *exc):
        for sig, h in self.old.items():
            signal.signal(sig, h)


@dataclass
class _Run:
    """What a training carries from epoch to epoch (built by _set_up)."""
    model: object
    optimizer: object
    loss_fn: object
    train_set: object
    val_set: object
    batch: int
    n_batches: int
    bf16: bool
    last_path: str
    best_path: str
    history: list
    best_map: float
    start_epoch: int
    skip_batches: int          # batches of start_epoch that the resumed run had done
    state: object              # the resumed last.pt until its epoch is done, else None


@dataclass
class _EpochTally:
    """Loss parts summed over the epoch's batches (box, obj, cls, total) and its start (wall s)."""
    sums: np.ndarray
    batches: int
    t0: float


def train(cfg, resume=False, log=print, on_batch=None):
    """Run (or resume) a training; returns the history (list of per-epoch dicts).

    on_batch(epoch, batches_done) -> True asks to stop as SIGINT would (tests use it)."""
    cfg.validate()
    torch.set_num_threads(max(1, int(cfg.threads)))
    os.makedirs(cfg.out, exist_ok=True)
    run = _set_up(cfg, resume, log)
    run.model.train()
    if run.start_epoch >= cfg.epochs:
        log("[train] already trained %d of %d epochs" % (run.start_epoch, cfg.epochs))
    with _Stop() as stop:
        for epoch in range(run.start_epoch, cfg.epochs):
            tally = _train_epoch(run, cfg, epoch, stop, on_batch, log)
            if tally is None:          # interrupted inside the epoch; last.pt has its batches
                return run.history
            _end_epoch(run, cfg, epoch, tally, log)
            if stop.requested:
                log("[train] interrupted after epoch %d; resume with --resume" % (epoch + 1))
                break
    return run.history


# -- set-up ------------------------------------------------------------------------------------
def _set_up(cfg, resume, log):
    """Model (new, pretrained or resumed), data, optimiser and loss of a training."""
    last_path, best_path = os.path.join(cfg.out, "last.pt"), os.path.join(cfg.out, "best.pt")
    history, best_map, start_epoch, skip_batches, state = [], -1.0, 0, 0, None
    if resume:
        state, model = _resumed_model(cfg, last_path)
        history = list(state.get("history", []))
        best_map = float(state.get("best_map", -1.0))
        start_epoch = int(state["epoch"])
        skip_batches = int(state.get("batches_done", 0))
        log("[train] resuming %s at epoch %d, batch %d (best mAP@0.5 so far %.4f)"
            % (last_path, start_epoch + 1, skip_batches, best_map))
    else:
        model = _new_model(cfg, log)
    batch = cfg.resolved_batch()
    train_set = YoloDataset(cfg.data, "train", cfg.img_size, augment=cfg.augment, seed=cfg.seed,
                            limit=cfg.limit_train or None)
    val_set = YoloDataset(cfg.data, "valid", cfg.img_size, augment=None, limit=cfg.limit_val or None)
    model = model.to(memory_format=torch.channels_last)     # oneDNN's fast layout on CPU
    optimizer = make_optimizer(cfg, model)
    if state is not None and state.get("optimizer"):
        optimizer.load_state_dict(state["optimizer"])
        if state.get("rng"):
            torch.set_rng_state(state["rng"]["torch"])
    n_batches = math.ceil(len(train_set) / batch)
    if cfg.max_batches:
        n_batches = min(n_batches, cfg.max_batches)
    run = _Run(model=model, optimizer=optimizer, loss_fn=YoloLoss(model), train_set=train_set, val_set=val_set,
               batch=batch, n_batches=n_batches, bf16=use_bf16(cfg), last_path=last_path, best_path=best_path,
               history=history, best_map=best_map, start_epoch=start_epoch, skip_batches=skip_batches, state=state)
    log("[train] %s: %d parameters, %d training / %d validation images, batch %d, %d batches per epoch, "
        "lr %g (%s), %s, %d threads" % (model.name, model.summary()["parameters"], len(train_set), len(val_set),
                                        batch, n_batches, cfg.lr, cfg.lr_schedule,
                                        "bf16 autocast" if run.bf16 else "fp32", cfg.threads))
    return run


def _resumed_model(cfg, last_path):
    """(last.pt's state, its model); the run's identity in ``cfg`` is last.pt's."""
    from .model import build_model_from_text
    if not os.path.exists(last_path):
        raise TrainConfigError("resume: %s does not exist (nothing to resume)" % last_path)
    state = ckpt_io.load_checkpoint(last_path)
    saved = TrainConfig.from_dict(state["train_config"])
    # Keep the run's identity; allow a longer run (epochs) and operational changes.
    for k in ("model", "batch_size", "lr", "lr_schedule", "lr_final_ratio", "warmup_epochs", "optimizer",
              "weight_decay", "img_size", "seed"):
        setattr(cfg, k, getattr(saved, k))
    cfg.augment = saved.augment
    model = build_model_from_text(state["cfg"], name=state.get("name"))
    model.load_state_dict(ckpt_io.unpack_state_dict(state["state_dict"]))
    return state, model


def _new_model(cfg, log):
    """cfg.model seeded with cfg.seed, from cfg.pretrained (.weights or a checkpoint) when given."""
    from .model import build_model
    from . import darknet_weights
    torch.manual_seed(cfg.seed)
    model = build_model(cfg.model)
    if not cfg.pretrained:
        return model
    if not cfg.pretrained.endswith(".weights"):
        src = ckpt_io.load_checkpoint_model(cfg.pretrained)
        model.load_state_dict(src.state_dict())
        log("[train] started from checkpoint %s" % cfg.pretrained)
        return model
    try:
        darknet_weights.load_darknet_weights(model, cfg.pretrained)
        log("[train] started from %s (same cfg)" % cfg.pretrained)
    except darknet_weights.WeightsError:
        darknet_weights.transfer_darknet_weights(model, cfg.pretrained, cfg.pretrained_classes)
        log("[train] started from %s (%d classes; new one-class heads)" % (cfg.pretrained, cfg.pretrained_classes))
    return model


# -- one epoch ---------------------------------------------------------------------------------
def _epoch_loader(run, cfg, epoch):
    """The epoch's batches in its (seed, epoch) order, from the first batch not done yet."""
    run.train_set.set_epoch(epoch)
    gen = torch.Generator().manual_seed(cfg.seed * 1000003 + epoch)
    order = torch.randperm(len(run.train_set), generator=gen).tolist()
    return torch.utils.data.DataLoader(
        torch.utils.data.Subset(run.train_set, order[run.skip_batches * run.batch:]), batch_size=run.batch,
        shuffle=False, num_workers=cfg.workers, collate_fn=collate, drop_last=False)


def _epoch_tally(run):
    """The tally of the epoch so far: the resumed one's partial sums, else zeros."""
    partial = run.state.get("partial") if (run.state is not None and run.skip_batches) else None
    sums = np.array(partial["sums"]) if partial else np.zeros(4)
    return _EpochTally(sums=sums, batches=int(partial["batches"]) if partial else 0,
                       t0=time.time() - (partial["seconds"] if partial else 0.0))


def _train_step(run, cfg, imgs, targets, lr):
    """One optimiser step at ``lr``; the loss parts, or None when the loss is not finite (no step)."""
    for g in run.optimizer.param_groups:
        g["lr"] = lr
    imgs = imgs.contiguous(memory_format=torch.channels_last)
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=run.bf16):
        heads = run.model(imgs)
    loss, parts = run.loss_fn([h.float() for h in heads], targets, imgs.shape[2:])
    if not torch.isfinite(loss):
        return None
    run.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(run.model.parameters(), cfg.grad_clip)
    run.optimizer.step()
    return parts


def _train_epoch(run, cfg, epoch, stop, on_batch, log):
    """The epoch's batches; its _EpochTally, or None when a stop request ended it (last.pt saved)."""
    loader = _epoch_loader(run, cfg, epoch)
    tally = _epoch_tally(run)
    last_save = time.time()
    bar = _bar(cfg, run.n_batches, run.skip_batches, "epoch %d/%d" % (epoch + 1, cfg.epochs))
    b_idx = run.skip_batches
    for imgs, targets, _ in loader:
        if b_idx >= run.n_batches:
            break
        lr = lr_at(cfg, epoch + b_idx / run.n_batches)
        parts = _train_step(run, cfg, imgs, targets, lr)
        if parts is not None:
            tally.sums += parts.numpy()
            tally.batches += 1
        b_idx += 1
        if on_batch is not None and on_batch(epoch, b_idx):
            stop.requested = True
        if bar is not None:
            bar.update(1)
            bar.set_postfix(loss="%.3f" % (tally.sums[3] / max(tally.batches, 1)), lr="%.1e" % lr)
        due = cfg.checkpoint_minutes and time.time() - last_save > 60 * cfg.checkpoint_minutes
        if (due or stop.requested) and b_idx < run.n_batches:
            _save_state(run.last_path, run.model, epoch, run.optimizer, run.history, cfg, run.best_map, b_idx,
                        dict(sums=tally.sums.tolist(), batches=tally.batches, seconds=time.time() - tally.t0))
            last_save = time.time()
            if stop.requested:
                if bar is not None:
                    bar.close()
                log("[train] interrupted in epoch %d after batch %d; saved %s (resume with --resume)"
                    % (epoch + 1, b_idx, run.last_path))
                return None
    if bar is not None:
        bar.close()
    run.skip_batches, run.state = 0, None
    return tally


# -- evaluation, checkpoints, curves -------------------------------------------------------------
def _end_epoch(run, cfg, epoch, tally, log):
    """The epoch's history record, validation (and best.pt), last.pt, history.json, curves.png."""
    mean = tally.sums / max(tally.batches, 1)
    rec = dict(epoch=epoch + 1, loss=float(mean[3]), box=float(mean[0]), obj=float(mean[1]),
               cls=float(mean[2]), lr=float(lr_at(cfg, epoch + 1 - 1e-9)), seconds=time.time() - tally.t0,
               val_map50=None)
    if (epoch + 1) % cfg.val_every == 0 or epoch + 1 == cfg.epochs:
        _validate_epoch(run, cfg, epoch, rec)
    run.history.append(rec)
    _save_state(run.last_path, run.model, epoch + 1, run.optimizer, run.history, cfg, run.best_map, 0, None)
    _write_json(os.path.join(cfg.out, "history.json"), run.history)
    _draw_curves(run, cfg, log)
    log("[train] epoch %d/%d: loss %.4f (box %.4f obj %.4f) val mAP@0.5 %s P %s R %s  %.0f s%s"
        % (epoch + 1, cfg.epochs, rec["loss"], rec["box"], rec["obj"], _f(rec.get("val_map50")),
           _f(rec.get("val_precision50")), _f(rec.get("val_recall50")), rec["seconds"],
           "  (best)" if rec.get("best") else ""))


def _validate_epoch(run, cfg, epoch, rec):
    """Validation AP into ``rec``; best.pt when the mAP@0.5 is the best so far."""
    tv = time.time()
    m = validate_model(run.model, run.val_set, cfg.val_conf_threshold, DetectorConfig.nms_threshold)
    r50 = m["iou_0.50"]
    rec.update(val_map50=r50["ap"], val_map25=m["iou_0.25"]["ap"], val_map75=m["iou_0.75"]["ap"],
               val_precision50=r50["precision"], val_recall50=r50["recall"], val_seconds=time.time() - tv)
    if r50["ap"] is not None and r50["ap"] > run.best_map:
        run.best_map = r50["ap"]
        ckpt_io.save_model(run.best_path, run.model, dtype="fp32",
                           meta=dict(epoch=epoch + 1, val_map50=run.best_map, train_config=cfg.to_dict()))
        rec["best"] = True


def _draw_curves(run, cfg, log):
    try:
        plot_history(run.history, os.path.join(cfg.out, "curves.png"), "%s on %s" % (run.model.name, cfg.data))
    except Exception as exc:  # plotting is a convenience
        log("[train] could not draw curves.png: %s" % exc)


def _f(v):
    return "-" if v is None else "%.4f" % v


def _save_state(path, model, epoch, optimizer, history, cfg, best_map, batches_done, partial):
    ckpt_io.save_training_state(path, model, epoch, optimizer, history, cfg.to_dict(), _rng_state(), best_map,
                                batches_done=int(batches_done), partial=partial)


def _write_json(path, obj):
    atomic_io.write_json(path, obj, allow_nan=True)


def _bar(cfg, total, initial, desc):
    if not cfg.progress:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=initial, desc=desc, unit="batch", dynamic_ncols=True, file=sys.stderr)
