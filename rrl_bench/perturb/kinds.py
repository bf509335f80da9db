"""The perturbation kinds a preset can use: name -> (parameters, implementation)."""
from __future__ import annotations

from dataclasses import dataclass

from rrl_bench.perturb.camera import CameraFov, CameraFovParams, CameraPose, CameraPoseParams
from rrl_bench.perturb.colors import ObjectColor, ObjectColorParams
from rrl_bench.perturb.lights import (LightColor, LightColorParams, LightDirection, LightDirectionParams,
                                      LightIntensity, LightIntensityParams, LightPosition, LightPositionParams)
from rrl_bench.perturb.objects import RandomObject, RandomObjectParams
from rrl_bench.perturb.params import Params
from rrl_bench.perturb.sensors import SensorDropout, SensorDropoutParams, SensorNoise, SensorNoiseParams
from rrl_bench.perturb.textures import Texture, TextureParams


@dataclass(frozen=True)
class Kind:
    name: str
    params: type[Params]
    impl: type
    visual: bool


KINDS: dict[str, Kind] = {k.name: k for k in [
    Kind("light_position", LightPositionParams, LightPosition, True),
    Kind("light_direction", LightDirectionParams, LightDirection, True),
    Kind("light_intensity", LightIntensityParams, LightIntensity, True),
    Kind("light_color", LightColorParams, LightColor, True),
    Kind("object_color", ObjectColorParams, ObjectColor, True),
    Kind("random_object", RandomObjectParams, RandomObject, True),
    Kind("camera_pose", CameraPoseParams, CameraPose, True),
    Kind("camera_fov", CameraFovParams, CameraFov, True),
    Kind("texture", TextureParams, Texture, True),
    Kind("sensor_noise", SensorNoiseParams, SensorNoise, False),
    Kind("sensor_dropout", SensorDropoutParams, SensorDropout, False),
]}
