"""orchard_yolo checkpoints: training state and compact shipped weights (ROS-free).

Every checkpoint is a dict of tensors and plain Python values, written with ``torch.save`` and
read only with ``torch.load(..., weights_only=True)``: a model file from elsewhere cannot run
code when loaded (a pickled object other than tensors / containers / numbers is refused).

Keys: ``format`` ("orchard_yolo"), ``version``, ``name`` (model name), ``cfg`` (the Darknet cfg
text, so a checkpoint is self-describing), ``state_dict``, ``dtype`` ("fp32" | "fp16" | "int8"),
and for training checkpoints ``epoch``, ``optimizer``, ``scheduler``, ``history``, ``rng``,
``train_config``; ``meta`` holds free-form provenance (dataset, command, evaluation).

``int8`` stores each convolution weight as int8 with one float32 scale per output channel
(symmetric), everything else as fp16: about a quarter of the fp32 size.
"""
import os
import pickle
import re
import zipfile

import torch
from orchard_plumbing import atomic_io

FORMAT = "orchard_yolo"
VERSION = 1
DTYPES = ("fp32", "fp16", "int8")


class CheckpointError(ValueError):
    """A checkpoint that cannot be loaded; the message says why."""


def load_checkpoint(path):
    """The dict of an orchard_yolo checkpoint, loaded with weights_only=True; a PyTorch-YOLOv3
    state dict (``torch.save(model.state_dict())`` of its Darknet) comes back as one without a cfg."""
    ckpt = _load_torch(path)
    theirs = pytorchyolo_state_dict(ckpt)
    if theirs is not None:
        return dict(format=FORMAT, version=VERSION, state_dict=theirs, source="pytorchyolo")
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise CheckpointError("%s: not an orchard_yolo checkpoint (no format=%r key) nor a PyTorch-YOLOv3 "
                              "state dict" % (path, FORMAT))
    if ckpt.get("version", 0) > VERSION:
        raise CheckpointError("%s: checkpoint version %s is newer than this code (%d)"
                              % (path, ckpt.get("version"), VERSION))
    return ckpt


# PyTorch-YOLOv3 names layer i's modules conv_i, batch_norm_i, leaky_i; orchard_yolo conv, bn, act.
_PYTORCHYOLO_KEY = re.compile(r"^module_list\.(\d+)\.(conv|batch_norm)_\1\.(.+)$")


def pytorchyolo_state_dict(obj):
    """``obj`` with PyTorch-YOLOv3's parameter names as orchard_yolo's, or None when it is not one."""
    if not isinstance(obj, dict) or not obj or not all(isinstance(v, torch.Tensor) for v in obj.values()):
        return None
    out = {}
    for key, value in obj.items():
        m = _PYTORCHYOLO_KEY.match(key)
        if m is None:
            return None
        out["module_list.%s.%s.%s" % (m.group(1), "conv" if m.group(2) == "conv" else "bn", m.group(3))] = value
    return out


def _load_torch(path):
    """torch.load(path, weights_only=True) with the refusals named."""
    if not os.path.exists(path):
        raise CheckpointError("%s: no such file" % path)
    if not zipfile.is_zipfile(path):
        raise CheckpointError("%s: not a readable checkpoint (not a torch.save zip archive)" % path)
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        found = re.search(r"Unsupported global: GLOBAL (\S+)", str(exc))
        raise CheckpointError("%s refused: it holds objects other than tensors and plain values%s, and "
                              "checkpoints are loaded with weights_only=True so that no code in them runs"
                              % (path, " (%s)" % found.group(1) if found else ""))
    except Exception as exc:  # zip / EOF errors of a damaged file
        raise CheckpointError("%s: not a readable checkpoint (%s: %s)" % (path, type(exc).__name__, exc))
    return ckpt


def _atomic_save(obj, path):
    atomic_io.write_with(path, lambda tmp: torch.save(obj, tmp))
    return path


def pack_state_dict(state_dict, dtype="fp32"):
    """A state_dict converted for storage (fp32 | fp16 | int8, see the module docstring)."""
    if dtype not in DTYPES:
        raise CheckpointError("dtype %r: one of %s" % (dtype, ", ".join(DTYPES)))
    out = {}
    for k, v in state_dict.items():
        v = v.detach().cpu()
        if not v.is_floating_point():
            out[k] = v.clone()
        elif dtype == "fp32":
            out[k] = v.float().clone()
        elif dtype == "int8" and v.dim() == 4:
            w = v.float()
            scale = w.abs().amax(dim=(1, 2, 3)).clamp_min(1e-12) / 127.0
            out[k + "::int8"] = torch.round(w / scale.view(-1, 1, 1, 1)).clamp(-127, 127).to(torch.int8)
            out[k + "::scale"] = scale
        else:
            out[k] = v.half()
    return out


def unpack_state_dict(packed):
    """Float32 state_dict of pack_state_dict's output."""
    out = {}
    for k, v in packed.items():
        if k.endswith("::scale"):
            continue
        if k.endswith("::int8"):
            base = k[:-len("::int8")]
            out[base] = v.float() * packed[base + "::scale"].view(-1, 1, 1, 1)
        elif v.is_floating_point():
            out[k] = v.float()
        else:
            out[k] = v
    return out


def save_model(path, model, dtype="fp32", meta=None, **extra):
    """Save a model (cfg text + weights) as an orchard_yolo checkpoint; extra keys are stored too."""
    ckpt = dict(format=FORMAT, version=VERSION, name=model.name, cfg=model.cfg_text, dtype=dtype,
                state_dict=pack_state_dict(model.state_dict(), dtype), meta=dict(meta or {}))
    ckpt.update(extra)
    return _atomic_save(ckpt, path)


def model_from_checkpoint(ckpt, cfg=None, path="checkpoint"):
    """Build the model of a loaded checkpoint dict and load its weights (float32, eval mode)."""
    from .model import build_model, build_model_from_text
    if cfg is not None:
        model = build_model(cfg)   # the state_dict check below decides whether it fits
    elif ckpt.get("cfg"):
        model = build_model_from_text(ckpt["cfg"], name=ckpt.get("name"))
    else:
        raise CheckpointError("%s holds no cfg (a PyTorch-YOLOv3 state dict never does): give the model name "
                              "or cfg path" % path)
    state = unpack_state_dict(ckpt["state_dict"])
    own = model.state_dict()
    missing = [k for k in own if k not in state]
    unexpected = [k for k in state if k not in own]
    if missing or unexpected:
        raise CheckpointError("%s does not fit %s: %d missing keys (first %s), %d unexpected (first %s)"
                              % (path, model.name, len(missing), missing[:1], len(unexpected), unexpected[:1]))
    for k, v in state.items():
        if tuple(v.shape) != tuple(own[k].shape):
            layer = k.split(".")[1] if k.startswith("module_list.") else k
            raise CheckpointError("%s does not fit %s at layer %s: %s has shape %s, the cfg needs %s"
                                  % (path, model.name, layer, k, tuple(v.shape), tuple(own[k].shape)))
    model.load_state_dict(state)
    return model.eval()


def load_checkpoint_model(path, cfg=None):
    return model_from_checkpoint(load_checkpoint(path), cfg, path)


def save_training_state(path, model, epoch, optimizer, history, train_config, rng, best_map, **extra):
    """Everything ``train --resume`` needs to go on exactly after ``epoch`` (completed epochs) and,
    inside an epoch, ``batches_done`` batches of the next one."""
    return save_model(path, model, dtype="fp32", epoch=int(epoch), optimizer=optimizer.state_dict(),
                      history=list(history), train_config=dict(train_config), rng=rng,
                      best_map=float(best_map), **extra)
