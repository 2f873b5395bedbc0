"""What a robot's downward tag camera sees and finds: the camera model, a ray-cast image
renderer, and the roundel detector."""

from .camera import CameraModel, bearings, camera_pose_in_world, project_points
from .detector import Detection, RoundelDetector
from .render import RenderedImage, render_camera_image

__all__ = [
    "CameraModel",
    "Detection",
    "RenderedImage",
    "RoundelDetector",
    "bearings",
    "camera_pose_in_world",
    "project_points",
    "render_camera_image",
]
