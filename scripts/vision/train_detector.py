#!/usr/bin/python3
"""Train Kestrel's small thermal detector (a CenterNet-style fully-convolutional net) on HIT-UAV.

Data: ../shared/data/thermal/hit-uav-trainval (CC BY 4.0, J. Suo et al., "HIT-UAV: A high-altitude
infrared thermal dataset for Unmanned Aerial Vehicle-based object detection", Scientific Data 10, 227
(2023)). train.txt is used for training only, val.txt for choosing only (the epoch, the score
calibration and the operating thresholds). HIT-UAV's test split (the 18 frames in thermal/hit-uav) is
never read here.

The net takes a 640x512 8-bit grey frame scaled to [0,1] (1x1xHxW) and returns at stride S (8 for
--arch sep8, the shipped net; 4 for tiny4, the earlier one; written to the JSON as "stride")
  heat  (1x4xH/SxW/S): per-class centre logits, classes person, car, bicycle, vehicle
  reg   (1x4xH/SxW/S): log box width and height in stride units, centre offset in the cell (x, y)
Training uses random 256x320 crops of (scale-jittered) frames (the net is fully convolutional).
Scores are made calibrated probabilities by Platt scaling per class, p = sigmoid(a*logit + b), fitted
on val detections labelled true/false positive at IoU >= 0.3; the operating threshold per class is the
one that maximises F1 on val. Everything goes to a sidecar JSON beside the ONNX file.

Reproducible from --seed for a given --threads (deterministic algorithms).
Usage: /usr/bin/python3 scripts/vision/train_detector.py --data ../shared/data/thermal/hit-uav-trainval \
          --out /tmp/det/sep8 --epochs 110 --threads 2 --eval-every 2 --seed 14
(the committed model's exact recipe, with the stages it took, is in docs/VISION.md)
"""
import argparse
import json
import math
import os
import random
import sys
import time
import xml.etree.ElementTree as ET

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voc_eval import CLASSES, VOC_TO_CLASS, read_voc, match_f1  # noqa: E402

STRIDE = 4
NC = len(CLASSES)
# A class whose best val F1 is below this is switched off (threshold 1): its detections would be mostly
# false (HIT-UAV's OtherVehicle, 12 val boxes, reached 0.065 at p >= 0.017 with the sep8 net).
MIN_VAL_F1 = 0.25


def conv_bn(cin, cout, k=3, s=1, d=1):
    return nn.Sequential(
        nn.Conv2d(cin, cout, k, s, padding=(k // 2) * d if k > 1 else 0, dilation=d, bias=False),
        nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def dws(c, cout=None, s=1):
    """Depthwise-separable 3x3 block: depthwise 3x3 (+BN, ReLU), pointwise 1x1 (+BN, ReLU). No dilation:
    OpenCV 4.6's dnn runs dilated depthwise convolutions on a slow generic path."""
    cout = cout or c
    return nn.Sequential(
        nn.Conv2d(c, c, 3, s, padding=1, groups=c, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True),
        nn.Conv2d(c, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class SeparableCenterNet8(nn.Module):
    """The shipped net (arch "sep8"): output at stride 8, encoder to stride 32 of depthwise-separable
    blocks, a three-level top-down decoder. About 2.5x faster than TinyCenterNet in OpenCV's dnn on one
    core: the stride-4 maps (the costly ones there) exist only in the stem."""
    stride = 8

    def __init__(self, w=16, c8=32, c16=96, c32=192, n16=3, n32=3):
        super().__init__()
        self.stem = nn.Sequential(nn.Conv2d(1, w, 4, 4, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True))
        self.s8 = nn.Sequential(dws(w, c8, s=2), dws(c8))
        self.s16 = nn.Sequential(dws(c8, c16, s=2), *[dws(c16) for _ in range(n16)])
        self.s32 = nn.Sequential(dws(c16, c32, s=2), *[dws(c32) for _ in range(n32)])
        self.lat32 = conv_bn(c32, c16, k=1)
        self.dec16 = dws(c16)
        self.lat16 = conv_bn(c16, c8, k=1)
        self.dec8 = dws(c8)
        self.heat = nn.Conv2d(c8, NC, 1)
        self.reg = nn.Conv2d(c8, 4, 1)
        self.heat.bias.data.fill_(-4.0)

    def forward(self, x):
        f8 = self.s8(self.stem(x))
        f16 = self.s16(f8)
        f32 = self.s32(f16)
        f16 = self.dec16(F.interpolate(self.lat32(f32), scale_factor=2.0, mode="nearest") + f16)
        u8 = self.dec8(F.interpolate(self.lat16(f16), scale_factor=2.0, mode="nearest") + f8)
        return self.heat(u8), self.reg(u8)


class TinyCenterNet(nn.Module):
    """Arch "tiny4" (the detector of sessions 4-9): a 4x4 stride-4 patch conv; an encoder to stride 16;
    a two-level top-down decoder; output at stride 4."""
    stride = 4

    def __init__(self, w=16):
        super().__init__()
        self.stem = nn.Sequential(nn.Conv2d(1, w, 4, 4, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True))
        self.s4 = conv_bn(w, w)
        self.s8 = nn.Sequential(conv_bn(w, 2 * w, s=2), conv_bn(2 * w, 2 * w))
        self.s16 = nn.Sequential(conv_bn(2 * w, 3 * w, s=2), conv_bn(3 * w, 3 * w, d=2))
        self.lat16 = conv_bn(3 * w, 2 * w, k=1)
        self.dec8 = conv_bn(2 * w, 2 * w)
        self.lat8 = conv_bn(2 * w, w, k=1)
        self.dec4 = conv_bn(w, w)
        self.heat = nn.Conv2d(w, NC, 1)
        self.reg = nn.Conv2d(w, 4, 1)
        self.heat.bias.data.fill_(-4.0)

    def forward(self, x):
        f4 = self.s4(self.stem(x))
        f8 = self.s8(f4)
        f16 = self.s16(f8)
        u8 = F.interpolate(self.lat16(f16), scale_factor=2.0, mode="nearest") + f8
        u8 = self.dec8(u8)
        u4 = F.interpolate(self.lat8(u8), scale_factor=2.0, mode="nearest") + f4
        u4 = self.dec4(u4)
        return self.heat(u4), self.reg(u4)


def load_split(root, split):
    names = [ln.strip() for ln in open(os.path.join(root, split + ".txt")) if ln.strip()]
    frames = []
    for n in names:
        img = cv2.imread(os.path.join(root, "JPEGImages", n + ".jpg"), cv2.IMREAD_GRAYSCALE)
        if img is None or img.shape != (512, 640):
            raise SystemExit(f"{n}.jpg: expected a 640x512 grey frame")
        boxes, dontcare = read_voc(os.path.join(root, "Annotations", n + ".xml"))
        frames.append((n, img, boxes, dontcare))
    return frames


def make_targets(boxes, dontcare, h, w):
    """Elliptical Gaussian centre heatmaps (TTFNet-style sigma), box regression at centres."""
    hs, ws = h // STRIDE, w // STRIDE
    heat = np.zeros((NC, hs, ws), np.float32)
    ignore = np.zeros((hs, ws), np.float32)
    reg = np.zeros((4, hs, ws), np.float32)
    regmask = np.zeros((hs, ws), np.float32)
    for (x0, y0, x1, y1) in dontcare:
        ignore[max(0, int(y0 / STRIDE)):max(0, int(y1 / STRIDE) + 1), max(0, int(x0 / STRIDE)):max(0, int(x1 / STRIDE) + 1)] = 1
    for (c, x0, y0, x1, y1) in boxes:
        bw, bh = (x1 - x0 + 1) / STRIDE, (y1 - y0 + 1) / STRIDE
        cx, cy = (x0 + x1 + 1) / 2 / STRIDE, (y0 + y1 + 1) / 2 / STRIDE
        ix, iy = int(cx), int(cy)
        if not (0 <= ix < ws and 0 <= iy < hs) or bw <= 0 or bh <= 0:
            continue
        sx, sy = max(0.5, bw / 6), max(0.5, bh / 6)
        rx, ry = int(3 * sx) + 1, int(3 * sy) + 1  # the Gaussian is drawn in its 3-sigma window only
        xa, xb, ya, yb = max(0, ix - rx), min(ws, ix + rx + 1), max(0, iy - ry), min(hs, iy + ry + 1)
        gy, gx = np.mgrid[ya:yb, xa:xb].astype(np.float32)
        g = np.exp(-((gx - ix) ** 2 / (2 * sx * sx) + (gy - iy) ** 2 / (2 * sy * sy)))
        heat[c, ya:yb, xa:xb] = np.maximum(heat[c, ya:yb, xa:xb], g)
        heat[c, iy, ix] = 1.0
        reg[:, iy, ix] = (math.log(bw), math.log(bh), cx - ix, cy - iy)
        regmask[iy, ix] = 1
    return heat, ignore, reg, regmask


def augment_frame(img, boxes, dc, rng, strong):
    """Scale jitter (a different altitude) on the whole frame; returns the float frame and its boxes."""
    if strong:
        s = math.exp(rng.uniform(math.log(0.7), math.log(1.4)))
        img = cv2.resize(img, (max(1, round(640 * s)), max(1, round(512 * s))),
                         interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)
        sx, sy = img.shape[1] / 640.0, img.shape[0] / 512.0
        boxes = [(c, x0 * sx, y0 * sy, (x1 + 1) * sx - 1, (y1 + 1) * sy - 1) for (c, x0, y0, x1, y1) in boxes]
        dc = [(x0 * sx, y0 * sy, (x1 + 1) * sx - 1, (y1 + 1) * sy - 1) for (x0, y0, x1, y1) in dc]
    return img, boxes, dc


def photometric(crop, rng, strong):
    """Gain, offset and gamma (day and night frames differ), and in the strong recipe blur and noise."""
    if not strong:
        gain = 0.8 + 0.4 * rng.random()
        return np.clip((crop - 0.5) * gain + 0.5 + 0.1 * (rng.random() - 0.5), 0, 1)
    crop = np.clip(crop, 0, 1) ** math.exp(rng.uniform(-0.4, 0.4))
    gain = math.exp(rng.uniform(math.log(0.6), math.log(1.6)))
    crop = (crop - crop.mean()) * gain + crop.mean() + rng.uniform(-0.15, 0.15)
    if rng.random() < 0.25:
        crop = cv2.GaussianBlur(crop, (0, 0), rng.uniform(0.5, 1.2))
    if rng.random() < 0.5:
        crop = crop + np.random.default_rng(rng.getrandbits(32)).normal(0, rng.uniform(0.005, 0.03), crop.shape).astype(np.float32)
    return np.clip(crop, 0, 1)


def sample_batch(frames, idx, rng, ch=256, cw=320, strong=False):
    imgs, heats, igns, regs, masks = [], [], [], [], []
    for i in idx:
        _, img, boxes, dc = frames[i]
        img, boxes, dc = augment_frame(img, boxes, dc, rng, strong)
        H, W = img.shape
        if H < ch or W < cw:  # a frame scaled down below the crop: zero-padded, as the C++ side pads
            pad = np.zeros((max(H, ch), max(W, cw)), img.dtype)
            pad[:H, :W] = img
            img, H, W = pad, pad.shape[0], pad.shape[1]
        y0 = rng.randrange(0, (H - ch) // STRIDE + 1) * STRIDE
        x0 = rng.randrange(0, (W - cw) // STRIDE + 1) * STRIDE
        flip = rng.random() < 0.5
        crop = img[y0:y0 + ch, x0:x0 + cw].astype(np.float32) / 255.0
        crop = photometric(crop, rng, strong)

        def shift(b):
            return (b[0] - x0, b[1] - y0, b[2] - x0, b[3] - y0)
        bx = []
        for (c, *b) in boxes:
            s = shift(b)
            ccx, ccy = (s[0] + s[2]) / 2, (s[1] + s[3]) / 2
            if 0 <= ccx < cw and 0 <= ccy < ch:
                bx.append((c, *s))
        dcs = [shift(b) for b in dc]
        if flip:
            crop = crop[:, ::-1]
            bx = [(c, cw - 1 - b2, b1, cw - 1 - b0, b3) for (c, b0, b1, b2, b3) in bx]
            dcs = [(cw - 1 - b2, b1, cw - 1 - b0, b3) for (b0, b1, b2, b3) in dcs]
        h, ig, r, m = make_targets(bx, dcs, ch, cw)
        imgs.append(np.ascontiguousarray(crop, dtype=np.float32)[None])
        heats.append(h); igns.append(ig); regs.append(r); masks.append(m)
    t = lambda a: torch.from_numpy(np.stack(a))  # noqa: E731
    return t(imgs), t(heats), t(igns), t(regs), t(masks)


def focal_loss(logit, gt, ignore):
    p = torch.sigmoid(logit).clamp(1e-4, 1 - 1e-4)
    pos = gt.eq(1).float()
    keep = 1 - ignore[:, None] * (1 - pos)
    pos_l = -torch.log(p) * (1 - p) ** 2 * pos
    neg_l = -torch.log(1 - p) * p ** 2 * (1 - gt) ** 4 * (1 - pos) * keep
    npos = pos.sum().clamp(min=1)
    return (pos_l.sum() + neg_l.sum()) / npos


def decode(heat_logit, reg, max_det=100, min_logit=-4.0):
    """Peaks (3x3 local maxima) of the heat logits -> [(class, logit, x0, y0, x1, y1)] in input pixels."""
    hl = heat_logit[0]
    pooled = F.max_pool2d(hl[None], 3, 1, 1)[0]
    peaks = (hl == pooled) & (hl > min_logit)
    c, y, x = torch.nonzero(peaks, as_tuple=True)
    v = hl[c, y, x]
    order = torch.argsort(v, descending=True)[:max_det]
    out = []
    r = reg[0]
    for k in order.tolist():
        cc, yy, xx = int(c[k]), int(y[k]), int(x[k])
        bw, bh = math.exp(float(r[0, yy, xx])) * STRIDE, math.exp(float(r[1, yy, xx])) * STRIDE
        cx, cy = (xx + float(r[2, yy, xx])) * STRIDE, (yy + float(r[3, yy, xx])) * STRIDE
        out.append((cc, float(v[k]), cx - bw / 2, cy - bh / 2, cx + bw / 2 - 1, cy + bh / 2 - 1))
    return out


def predict(model, frames):
    model.eval()
    res = []
    with torch.no_grad():
        for (n, img, boxes, dc) in frames:
            x = torch.from_numpy(img.astype(np.float32) / 255.0)[None, None]
            h, r = model(x)
            res.append((n, decode(h, r), boxes, dc))
    return res


def fit_platt(logits, labels, iters=500):
    """Platt scaling p = sigmoid(a*z + b) by Newton-free gradient descent on the log loss."""
    z = torch.tensor(logits, dtype=torch.float64)
    y = torch.tensor(labels, dtype=torch.float64)
    a = torch.tensor(1.0, dtype=torch.float64, requires_grad=True)
    b = torch.tensor(0.0, dtype=torch.float64, requires_grad=True)
    opt = torch.optim.LBFGS([a, b], max_iter=iters, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = F.binary_cross_entropy_with_logits(a * z + b, y)
        loss.backward()
        return loss
    opt.step(closure)
    return float(a), float(b)


def ece(probs, labels, bins=10):
    probs, labels = np.asarray(probs), np.asarray(labels)
    total, err, table = len(probs), 0.0, []
    for i in range(bins):
        lo, hi = i / bins, (i + 1) / bins
        m = (probs >= lo) & ((probs < hi) if i < bins - 1 else (probs <= hi))
        if m.sum() == 0:
            continue
        conf, acc = probs[m].mean(), labels[m].mean()
        err += m.sum() / total * abs(conf - acc)
        table.append({"bin": [lo, hi], "n": int(m.sum()), "mean_p": float(conf), "frac_true": float(acc)})
    return err, table


def evaluate(preds, calib=None, thresholds=None):
    """Per class: labelled detections (logit, tp) and best-F1 threshold / F1 at a given threshold."""
    out = {}
    for c, name in enumerate(CLASSES):
        per_img = []
        for (n, dets, boxes, dc) in preds:
            d = [(lg, b) for (cc, lg, *b) in dets if cc == c]
            g = [b for (cc, *b) in boxes if cc == c]
            per_img.append((d, g, dc))
        npos = sum(len(g) for (_, g, _) in per_img)
        labelled = []
        for (d, g, dc) in per_img:
            labelled += match_f1(d, g, dc, 0.3)
        labelled.sort(key=lambda t: -t[0])
        res = {"n_gt": npos, "labelled": labelled}
        best = (0.0, 1e9, 0, 0)
        tp = fp = 0
        for (lg, ok) in labelled:
            tp += ok
            fp += 1 - ok
            f1 = 2 * tp / (tp + fp + npos) if npos else 0
            if f1 > best[0]:
                best = (f1, lg, tp, fp)
        res["best_f1"], res["best_logit"] = best[0], best[1]
        out[name] = res
    return out


def export(model, path):
    model.eval()
    dummy = torch.zeros(1, 1, 512, 640)
    torch.onnx.export(model, dummy, path, input_names=["image"], output_names=["heat", "reg"],
                      opset_version=11, do_constant_folding=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True, help="output stem: writes STEM.onnx, STEM.json, STEM.pt")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--arch", choices=["sep8", "tiny4"], default="sep8",
                    help="sep8: the shipped stride-8 separable net; tiny4: the stride-4 net of sessions 4-9")
    ap.add_argument("--width", type=int, default=16, help="tiny4 only: its channel width")
    ap.add_argument("--aug", choices=["strong", "light"], default="strong",
                    help="strong: scale 0.7-1.4, gamma, gain 0.6-1.6, blur, noise; light: the tiny4 recipe")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch CPU threads; a run is reproducible for a given seed and thread count")
    ap.add_argument("--eval-every", type=int, default=1, help="choose on val every N epochs (and the last)")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--time-budget-min", type=float, default=40.0)
    ap.add_argument("--init", help="start from these weights (STEM.pt of an earlier run): a second,"
                    " low-learning-rate stage when the first was cut by its time budget")
    args = ap.parse_args()

    global STRIDE
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    rng = random.Random(args.seed)
    torch.use_deterministic_algorithms(True)

    t0 = time.time()
    train = load_split(args.data, "train")
    val = load_split(args.data, "val")
    print(f"loaded {len(train)} train, {len(val)} val frames in {time.time() - t0:.0f} s", flush=True)

    model = SeparableCenterNet8() if args.arch == "sep8" else TinyCenterNet(args.width)
    STRIDE = model.stride
    if args.init:
        model.load_state_dict(torch.load(args.init))
        print(f"initialised from {args.init}", flush=True)
    nparam = sum(p.numel() for p in model.parameters())
    print(f"params {nparam}", flush=True)
    steps_per_epoch = len(train) // args.batch
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    total = steps_per_epoch * args.epochs
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=total, pct_start=0.1)
    best_score, best_state, best_epoch = -1, None, -1
    start = time.time()
    for ep in range(args.epochs):
        model.train()
        order = list(range(len(train)))
        rng.shuffle(order)
        lsum = 0.0
        for s in range(steps_per_epoch):
            x, hg, ig, rg, rm = sample_batch(train, order[s * args.batch:(s + 1) * args.batch], rng,
                                          strong=args.aug == "strong")
            hl, rp = model(x)
            lh = focal_loss(hl, hg, ig)
            m = rm[:, None]
            n = rm.sum().clamp(min=1)
            lwh = (F.smooth_l1_loss(rp[:, :2], rg[:, :2], reduction="none") * m).sum() / n
            loff = (F.l1_loss(rp[:, 2:], rg[:, 2:], reduction="none") * m).sum() / n
            loss = lh + 0.5 * lwh + loff
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            lsum += float(loss)
        if (ep + 1) % args.eval_every and ep + 1 < args.epochs:
            print(f"epoch {ep + 1}/{args.epochs} loss {lsum / steps_per_epoch:.3f}  "
                  f"[{(time.time() - start) / 60:.1f} min]", flush=True)
            continue
        ev = evaluate(predict(model, val))
        score = ev["person"]["best_f1"] + ev["car"]["best_f1"]
        el = (time.time() - start) / 60
        print(f"epoch {ep + 1}/{args.epochs} loss {lsum / steps_per_epoch:.3f} val best-F1 " +
              " ".join(f"{k} {v['best_f1']:.3f}" for k, v in ev.items()) + f"  [{el:.1f} min]", flush=True)
        if score > best_score:
            best_score, best_epoch = score, ep + 1
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
            torch.save(best_state, args.out + ".pt")
        if el / (ep + 1) * (ep + 2) > args.time_budget_min and ep + 1 < args.epochs:
            print(f"stopping: the next epoch would exceed the {args.time_budget_min} min budget", flush=True)
            break

    model.load_state_dict(best_state)
    preds = predict(model, val)
    ev = evaluate(preds)
    meta = {"model": os.path.basename(args.out) + ".onnx", "input": {"width": 640, "height": 512,
            "scale": 1.0 / 255.0}, "stride": STRIDE, "classes": CLASSES, "seed": args.seed,
            "arch": args.arch, "threads": args.threads, "aug": args.aug,
            "epochs_run": ep + 1, "chosen_epoch": best_epoch, "params": nparam,
            "licence": "weights trained on HIT-UAV (CC BY 4.0), J. Suo et al., Scientific Data 10, 227 (2023)",
            "calibration": {}, "val": {}}
    for name in CLASSES:
        lab = ev[name]["labelled"]
        if len(lab) >= 10 and 0 < sum(ok for _, ok in lab) < len(lab):
            a, b = fit_platt([lg for lg, _ in lab], [ok for _, ok in lab])
        else:
            a, b = 1.0, 0.0
        probs = [1 / (1 + math.exp(-(a * lg + b))) for lg, _ in lab]
        e, table = ece(probs, [ok for _, ok in lab])
        thr_logit = ev[name]["best_logit"]
        thr_p = 1 / (1 + math.exp(-(a * thr_logit + b))) if thr_logit < 1e8 else 1.0
        meta["calibration"][name] = {"a": a, "b": b, "threshold": thr_p}
        if ev[name]["best_f1"] < MIN_VAL_F1 or a <= 0:  # a class the net has not learnt is not reported
            meta["calibration"][name].update(threshold=1.0, disabled=f"val F1 below {MIN_VAL_F1}: the class is not reported")
        meta["val"][name] = {"n_gt": ev[name]["n_gt"], "f1": ev[name]["best_f1"], "ece": e,
                             "n_detections": len(lab), "reliability": table}
        print(f"{name}: val F1 {ev[name]['best_f1']:.3f} at p >= {thr_p:.3f}; Platt a={a:.3f} b={b:.3f}; "
              f"ECE {e:.3f} over {len(lab)} detections", flush=True)
    export(model, args.out + ".onnx")
    with open(args.out + ".json", "w") as f:
        json.dump(meta, f, indent=1)
    print(f"wrote {args.out}.onnx ({os.path.getsize(args.out + '.onnx')} bytes) and {args.out}.json", flush=True)


if __name__ == "__main__":
    main()
