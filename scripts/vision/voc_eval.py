"""VOC box reading and F1 matching shared by train_detector.py and score.py.

Classes follow the `kestrel vision detect` contract: person, car, bicycle, vehicle (HIT-UAV's
OtherVehicle). DontCare boxes are regions where an unmatched detection counts neither way.
Matching: per image and class, detections in descending score order each take the unmatched ground
truth box of highest IoU if that IoU >= the threshold (true positive); otherwise a false positive,
unless its centre lies in a DontCare box (then it is dropped). Coordinates are inclusive pixels.
"""
import xml.etree.ElementTree as ET

CLASSES = ["person", "car", "bicycle", "vehicle"]
VOC_TO_CLASS = {"Person": 0, "Car": 1, "Bicycle": 2, "OtherVehicle": 3}


def read_voc(path):
    """-> ([(class_index, x0, y0, x1, y1)], [dontcare (x0, y0, x1, y1)])"""
    root = ET.parse(path).getroot()
    boxes, dontcare = [], []
    for obj in root.iter("object"):
        name = obj.findtext("name")
        bb = obj.find("bndbox")
        b = tuple(float(bb.findtext(k)) for k in ("xmin", "ymin", "xmax", "ymax"))
        if name in VOC_TO_CLASS:
            boxes.append((VOC_TO_CLASS[name], *b))
        elif name == "DontCare":
            dontcare.append(b)
        else:
            raise ValueError(f"{path}: unknown class {name!r}")
    return boxes, dontcare


def iou(a, b):
    ix = min(a[2], b[2]) - max(a[0], b[0]) + 1
    iy = min(a[3], b[3]) - max(a[1], b[1]) + 1
    if ix <= 0 or iy <= 0:
        return 0.0
    inter = ix * iy
    area = lambda r: (r[2] - r[0] + 1) * (r[3] - r[1] + 1)  # noqa: E731
    return inter / (area(a) + area(b) - inter)


def match_f1(dets, gts, dontcare, thr=0.3):
    """dets [(score, box)], gts [box] -> [(score, 1 if true positive else 0)] (DontCare FPs dropped)."""
    used = [False] * len(gts)
    out = []
    for score, box in sorted(dets, key=lambda d: -d[0]):
        best, bi = thr, -1
        for i, g in enumerate(gts):
            if not used[i]:
                v = iou(box, g)
                if v >= best:
                    best, bi = v, i
        if bi >= 0:
            used[bi] = True
            out.append((score, 1))
        else:
            cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
            if any(d[0] <= cx <= d[2] and d[1] <= cy <= d[3] for d in dontcare):
                continue
            out.append((score, 0))
    return out
