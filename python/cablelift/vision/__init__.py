"""What a robot's downward tag camera sees: the camera model and a ray-cast image renderer."""

from .camera import CameraModel, bearings, camera_pose_in_world, project_points
from .render import RenderedImage, render_camera_image

__all__ = [
    "CameraModel",
    "RenderedImage",
    "bearings",
    "camera_pose_in_world",
    "project_points",
    "render_camera_image",
]
