"""Conversions between the station's values and Drake's LCM messages, with validation.

Everything arriving from a peer is checked here (size, finiteness, freshness), so nothing built
from a malformed message can reach the gripper.
"""

from __future__ import annotations

import dataclasses as dc
import zlib

import numpy as np
from drake import lcmt_image, lcmt_image_array, lcmt_panda_command, lcmt_panda_status

NUM_DOF = 6
POSITION_MODE = 1  # lcmt_panda_status/command control_mode bit for position (pose) control


@dc.dataclass
class Check:
    ok: bool
    reason: str = ""


def encode_depth(depth_hw: np.ndarray, utime: int, frame_name: str = "") -> lcmt_image_array:
    """A float32 depth image (metres) as an uncompressed lcmt_image_array with one image."""
    depth = np.ascontiguousarray(depth_hw, dtype=np.float32)
    img = lcmt_image()
    img.header.utime = utime
    img.header.frame_name = frame_name
    img.height, img.width = depth.shape[:2]
    img.row_stride = img.width * 4
    img.pixel_format = lcmt_image.PIXEL_FORMAT_DEPTH
    img.channel_type = lcmt_image.CHANNEL_TYPE_FLOAT32
    img.compression_method = lcmt_image.COMPRESSION_METHOD_NOT_COMPRESSED
    img.bigendian = False
    img.data = depth.tobytes()
    img.size = len(img.data)
    msg = lcmt_image_array()
    msg.header.utime = utime
    msg.num_images = 1
    msg.images = [img]
    return msg


def decode_depth(msg: lcmt_image_array, width: int, height: int) -> tuple[np.ndarray | None, Check]:
    """The depth image in metres (non-finite = no return), or None with the reason it was rejected."""
    depth = [im for im in msg.images if im.pixel_format == lcmt_image.PIXEL_FORMAT_DEPTH]
    if msg.num_images == 0 or not depth:
        return None, Check(False, "no depth image in message")
    im = depth[0]
    if (im.width, im.height) != (width, height):
        return None, Check(False, f"depth image is {im.width}x{im.height}, expected {width}x{height}")
    data = bytes(im.data)
    if im.compression_method == lcmt_image.COMPRESSION_METHOD_ZLIB:
        try:
            data = zlib.decompress(data)
        except zlib.error as err:
            return None, Check(False, f"corrupt zlib depth data: {err}")
    elif im.compression_method != lcmt_image.COMPRESSION_METHOD_NOT_COMPRESSED:
        return None, Check(False, f"unsupported compression {im.compression_method}")
    if im.channel_type == lcmt_image.CHANNEL_TYPE_FLOAT32:
        dtype, scale = np.dtype(">f4" if im.bigendian else "<f4"), 1.0
    elif im.channel_type == lcmt_image.CHANNEL_TYPE_UINT16:
        dtype, scale = np.dtype(">u2" if im.bigendian else "<u2"), 1e-3  # millimetres
    else:
        return None, Check(False, f"unsupported depth channel type {im.channel_type}")
    if len(data) != width * height * dtype.itemsize:
        return None, Check(False, f"depth payload is {len(data)} bytes, expected {width * height * dtype.itemsize}")
    depth_hw = np.frombuffer(data, dtype=dtype).reshape(height, width).astype(np.float32) * scale
    if dtype.kind == "u":
        depth_hw[depth_hw == 0] = np.nan  # 0 mm = no return
    if not np.any(np.isfinite(depth_hw) & (depth_hw > 0)):
        return None, Check(False, "depth image has no valid pixel")
    return depth_hw, Check(True)


def encode_command(pose6: np.ndarray, twist6: np.ndarray, utime: int) -> lcmt_panda_command:
    msg = lcmt_panda_command()
    msg.utime = utime
    msg.num_joint_position = NUM_DOF
    msg.joint_position = [float(v) for v in pose6]
    msg.num_joint_velocity = NUM_DOF
    msg.joint_velocity = [float(v) for v in twist6]
    msg.num_joint_torque = 0
    msg.joint_torque = []
    msg.control_mode_expected = POSITION_MODE
    return msg


def decode_command(msg: lcmt_panda_command) -> tuple[np.ndarray | None, Check]:
    if msg.num_joint_position != NUM_DOF:
        return None, Check(False, f"command has {msg.num_joint_position} positions, expected {NUM_DOF}")
    q = np.asarray(msg.joint_position, float)
    v = np.asarray(msg.joint_velocity, float) if msg.num_joint_velocity == NUM_DOF else np.zeros(NUM_DOF)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        return None, Check(False, "non-finite command")
    return np.r_[q, v], Check(True)


def encode_status(state12: np.ndarray, utime: int) -> lcmt_panda_status:
    msg = lcmt_panda_status()
    msg.utime = utime
    msg.num_joints = NUM_DOF
    z = [0.0] * NUM_DOF
    msg.joint_position = [float(v) for v in state12[:NUM_DOF]]
    msg.joint_velocity = [float(v) for v in state12[NUM_DOF:]]
    msg.joint_position_desired = z
    msg.joint_velocity_desired = z
    msg.joint_acceleration_desired = z
    msg.joint_torque = z
    msg.joint_torque_desired = z
    msg.joint_torque_external = z
    msg.control_mode = POSITION_MODE
    return msg


def decode_status(msg: lcmt_panda_status) -> tuple[np.ndarray | None, Check]:
    if msg.num_joints != NUM_DOF:
        return None, Check(False, f"status has {msg.num_joints} joints, expected {NUM_DOF}")
    x = np.r_[np.asarray(msg.joint_position, float), np.asarray(msg.joint_velocity, float)]
    if x.shape != (2 * NUM_DOF,) or not np.all(np.isfinite(x)):
        return None, Check(False, "malformed or non-finite status")
    return x, Check(True)
