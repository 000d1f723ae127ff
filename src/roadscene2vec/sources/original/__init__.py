"""Readers and writers of the original roadscene2vec clip-folder layout (both recorder versions)."""

from roadscene2vec.sources.original.coords import (
    carla_to_world,
    heading_rad_to_yaw_deg,
    yaw_deg_to_heading_rad,
)
from roadscene2vec.sources.original.images import EncodedImage, check_image_file, decode_image, list_images
from roadscene2vec.sources.original.names import actor_kind_from_name, sign_kind_from_name
from roadscene2vec.sources.original.reader import (
    ORIGINAL_FRAME_PERIOD_S,
    ReadInfo,
    read_clip,
    read_clip_with_info,
)
from roadscene2vec.sources.original.sidecar import SCHEMA_VERSION, read_sidecar
from roadscene2vec.sources.original.writer import write_clip

__all__ = [
    "ORIGINAL_FRAME_PERIOD_S",
    "EncodedImage",
    "SCHEMA_VERSION",
    "ReadInfo",
    "actor_kind_from_name",
    "carla_to_world",
    "check_image_file",
    "decode_image",
    "heading_rad_to_yaw_deg",
    "list_images",
    "read_clip",
    "read_clip_with_info",
    "read_sidecar",
    "sign_kind_from_name",
    "write_clip",
    "yaw_deg_to_heading_rad",
]
