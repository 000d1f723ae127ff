"""COCO-2017 class names and their mapping to roadscene2vec's detection kinds.

The original tool types a detection by exact, case-sensitive membership of the COCO name in its
synonym lists, so with its default config only ``car`` and ``bicycle`` survive
(roadscene2vec-behaviour.md §3.2). Here every road-user class of COCO is kept:

=================  =================
COCO name          detection kind
=================  =================
car                car
truck              truck
bus                bus
motorcycle         motorcycle
bicycle            bicycle
person             pedestrian
traffic light      traffic_light
stop sign          sign
=================  =================

Names are compared case-insensitively with ``_``/``-`` read as spaces, so ``"Traffic_Light"``
and VOC's ``"motorbike"`` map too. Everything else (airplane, dog, ...) is dropped.

Three numberings exist and each backend uses one: torchvision uses the original category ids
(1..90 with gaps, 0 = background; :data:`TORCHVISION_COCO_NAMES`), Detectron2 and YOLO the
contiguous indices 0..79 (:data:`COCO_NAMES`).
"""

from __future__ import annotations

from collections.abc import Mapping

#: The 80 COCO "thing" classes with their original category ids.
COCO_CATEGORIES: tuple[tuple[int, str], ...] = (
    (1, "person"), (2, "bicycle"), (3, "car"), (4, "motorcycle"), (5, "airplane"), (6, "bus"),
    (7, "train"), (8, "truck"), (9, "boat"), (10, "traffic light"), (11, "fire hydrant"),
    (13, "stop sign"), (14, "parking meter"), (15, "bench"), (16, "bird"), (17, "cat"), (18, "dog"),
    (19, "horse"), (20, "sheep"), (21, "cow"), (22, "elephant"), (23, "bear"), (24, "zebra"),
    (25, "giraffe"), (27, "backpack"), (28, "umbrella"), (31, "handbag"), (32, "tie"),
    (33, "suitcase"), (34, "frisbee"), (35, "skis"), (36, "snowboard"), (37, "sports ball"),
    (38, "kite"), (39, "baseball bat"), (40, "baseball glove"), (41, "skateboard"), (42, "surfboard"),
    (43, "tennis racket"), (44, "bottle"), (46, "wine glass"), (47, "cup"), (48, "fork"),
    (49, "knife"), (50, "spoon"), (51, "bowl"), (52, "banana"), (53, "apple"), (54, "sandwich"),
    (55, "orange"), (56, "broccoli"), (57, "carrot"), (58, "hot dog"), (59, "pizza"), (60, "donut"),
    (61, "cake"), (62, "chair"), (63, "couch"), (64, "potted plant"), (65, "bed"),
    (67, "dining table"), (70, "toilet"), (72, "tv"), (73, "laptop"), (74, "mouse"), (75, "remote"),
    (76, "keyboard"), (77, "cell phone"), (78, "microwave"), (79, "oven"), (80, "toaster"),
    (81, "sink"), (82, "refrigerator"), (84, "book"), (85, "clock"), (86, "vase"), (87, "scissors"),
    (88, "teddy bear"), (89, "hair drier"), (90, "toothbrush"),
)
#: Contiguous class names (index = Detectron2 / YOLO class id).
COCO_NAMES: tuple[str, ...] = tuple(name for _, name in COCO_CATEGORIES)
#: torchvision's label list: index = category id, ``"__background__"`` at 0, ``"N/A"`` in the gaps.
TORCHVISION_COCO_NAMES: tuple[str, ...] = tuple(
    "__background__" if i == 0 else dict(COCO_CATEGORIES).get(i, "N/A") for i in range(91)
)

#: COCO name (normalised) -> detection kind. Classes not listed are dropped.
COCO_TO_KIND: Mapping[str, str] = {
    "car": "car",
    "truck": "truck",
    "bus": "bus",
    "motorcycle": "motorcycle",
    "motorbike": "motorcycle",
    "bicycle": "bicycle",
    "person": "pedestrian",
    "pedestrian": "pedestrian",
    "traffic light": "traffic_light",
    "stop sign": "sign",
}


def normalise_name(name: str) -> str:
    """Lower-case, ``_``/``-`` as spaces, single spaces (``"Traffic_Light"`` -> ``"traffic light"``)."""
    return " ".join(str(name).replace("_", " ").replace("-", " ").lower().split())


def kind_from_name(name: str, mapping: Mapping[str, str] | None = None) -> str | None:
    """Detection kind of a class name, or ``None`` when the class is not a road user.

    Args:
        name: A class name as a detector reports it (COCO, VOC or our own kinds).
        mapping: Normalised name -> kind; default :data:`COCO_TO_KIND` plus our own kinds.
    """
    from roadscene2vec.detect.detections import DETECTION_KINDS

    key = normalise_name(name)
    table = COCO_TO_KIND if mapping is None else mapping
    if key in table:
        return table[key]
    own = key.replace(" ", "_")
    return own if mapping is None and own in DETECTION_KINDS else None


def kinds_for_names(names: Mapping[int, str] | tuple[str, ...], mapping: Mapping[str, str] | None = None
                    ) -> dict[int, str | None]:
    """Class id -> detection kind for a backend's whole label list."""
    items = names.items() if isinstance(names, Mapping) else enumerate(names)
    return {int(i): kind_from_name(n, mapping) for i, n in items}
