"""YOLOv3 training loss (ROS-free).

The loss of PyTorch-YOLOv3 (the implementation the paper trained with, section 8.1), which follows
Ultralytics' YOLOv3: a target is assigned to every anchor of every scale whose width and height
ratios to the box are within ``anchor_t`` (4), in the cell holding the box centre; the box term is
1 - CIoU of the decoded box (sigmoid offsets, exp-scaled anchors, as the Darknet decoding), the
objectness target is that IoU (so no ignore threshold is needed), and the class term is binary
cross-entropy (skipped for a single class, where it carries no information). Objectness is
balanced across scales (stride 8 / 16 / 32: 4.0 / 1.0 / 0.4).
"""
import math

import torch
import torch.nn as nn

OBJ_BALANCE = {8: 4.0, 16: 1.0, 32: 0.4}


def bbox_ciou(box1, box2, eps=1e-7):
    """Complete IoU of paired xywh boxes (N, 4) (Zheng et al. 2020)."""
    b1_x1, b1_x2 = box1[:, 0] - box1[:, 2] / 2, box1[:, 0] + box1[:, 2] / 2
    b1_y1, b1_y2 = box1[:, 1] - box1[:, 3] / 2, box1[:, 1] + box1[:, 3] / 2
    b2_x1, b2_x2 = box2[:, 0] - box2[:, 2] / 2, box2[:, 0] + box2[:, 2] / 2
    b2_y1, b2_y2 = box2[:, 1] - box2[:, 3] / 2, box2[:, 1] + box2[:, 3] / 2
    inter = (torch.min(b1_x2, b2_x2) - torch.max(b1_x1, b2_x1)).clamp(0) * \
            (torch.min(b1_y2, b2_y2) - torch.max(b1_y1, b2_y1)).clamp(0)
    w1, h1 = box1[:, 2], box1[:, 3] + eps
    w2, h2 = box2[:, 2], box2[:, 3] + eps
    union = w1 * h1 + w2 * h2 - inter + eps
    iou = inter / union
    cw = torch.max(b1_x2, b2_x2) - torch.min(b1_x1, b2_x1)
    ch = torch.max(b1_y2, b2_y2) - torch.min(b1_y1, b2_y1)
    c2 = cw ** 2 + ch ** 2 + eps
    rho2 = ((b2_x1 + b2_x2 - b1_x1 - b1_x2) ** 2 + (b2_y1 + b2_y2 - b1_y1 - b1_y2) ** 2) / 4
    v = (4 / math.pi ** 2) * torch.pow(torch.atan(w2 / h2) - torch.atan(w1 / h1), 2)
    with torch.no_grad():
        alpha = v / (v - iou + (1 + eps))
    return iou - (rho2 / c2 + v * alpha)


class YoloLoss:
    """Callable ``(heads, targets) -> (loss, components)`` for a Darknet model.

    heads: the training-mode outputs (one (B, A, Gy, Gx, 5 + C) tensor per [yolo] layer);
    targets: (T, 6) ``image index, class, cx, cy, w, h`` normalised to the input size.
    components: tensor ``box, obj, cls, total`` (detached) for logging.
    """

    def __init__(self, model, box_gain=0.05, obj_gain=1.0, cls_gain=0.5, anchor_t=4.0):
        self.model = model
        self.box_gain, self.obj_gain, self.cls_gain = box_gain, obj_gain, cls_gain
        self.anchor_t = anchor_t
        self.bce = nn.BCEWithLogitsLoss()

    def __call__(self, heads, targets, img_hw):
        device = heads[0].device
        lbox = torch.zeros(1, device=device)
        lobj = torch.zeros(1, device=device)
        lcls = torch.zeros(1, device=device)
        for li, p in zip(self.model.yolo_indices, heads):
            layer = self.model.module_list[li]
            b_sz, na, gy, gx, no = p.shape
            stride = img_hw[0] / gy
            anchors = layer.anchors.to(device) / stride                   # grid units
            tobj = torch.zeros(p.shape[:4], device=device, dtype=p.dtype)
            b, a, gj, gi, tbox, tcls, anch = self._assign(targets, anchors, gx, gy)
            if b.numel():
                ps = p[b, a, gj, gi]
                pxy = ps[:, 0:2].sigmoid()
                pwh = torch.exp(ps[:, 2:4].clamp(max=6.0)) * anch
                iou = bbox_ciou(torch.cat((pxy, pwh), 1), tbox)
                lbox = lbox + (1.0 - iou).mean()
                tobj[b, a, gj, gi] = iou.detach().clamp(0).to(tobj.dtype)
                if layer.nc > 1:
                    t = torch.zeros_like(ps[:, 5:])
                    t[torch.arange(len(tcls)), tcls] = 1.0
                    lcls = lcls + self.bce(ps[:, 5:], t)
            lobj = lobj + self.bce(p[..., 4], tobj) * OBJ_BALANCE.get(int(round(stride)), 1.0)
        lbox, lobj, lcls = lbox * self.box_gain, lobj * self.obj_gain, lcls * self.cls_gain
        b_sz = heads[0].shape[0]
        loss = (lbox + lobj + lcls) * b_sz
        return loss, torch.cat((lbox, lobj, lcls, loss / b_sz)).detach()

    def _assign(self, targets, anchors, gx, gy):
        na = anchors.shape[0]
        device = anchors.device
        if targets.numel() == 0:
            e = torch.zeros(0, dtype=torch.long, device=device)
            return e, e, e, e, torch.zeros(0, 4, device=device), e, torch.zeros(0, 2, device=device)
        gain = torch.tensor([1, 1, gx, gy, gx, gy], dtype=targets.dtype, device=device)
        t = targets * gain                                                  # (T, 6) in grid units
        r = t[None, :, 4:6] / anchors[:, None, :]                           # (A, T, 2)
        ok = torch.max(r, 1.0 / r).max(2)[0] < self.anchor_t
        a = torch.arange(na, device=device).view(na, 1).expand(na, t.shape[0])[ok]
        t = t[None].expand(na, -1, -1)[ok]
        b, c = t[:, 0].long(), t[:, 1].long()
        gxy, gwh = t[:, 2:4], t[:, 4:6]
        gij = gxy.long()
        gi = gij[:, 0].clamp(0, gx - 1)
        gj = gij[:, 1].clamp(0, gy - 1)
        tbox = torch.cat((gxy - torch.stack((gi, gj), 1).to(gxy.dtype), gwh), 1)
        return b, a, gj, gi, tbox, c, anchors[a]
