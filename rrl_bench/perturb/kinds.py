"""The perturbation kinds a preset can use: name -> (parameters, implementation)."""
from __future__ import annotations

from dataclasses import dataclass

from rrl_bench.perturb.camera import CameraFov, CameraFovParams, CameraPose, CameraPoseParams
from rrl_bench.perturb.colors import ObjectColor, ObjectColorParams
from rrl_bench.perturb.lights import (LightColor, LightColorParams, LightDirection, LightDirectionParams,
                                      LightIntensity, LightIntensityParams, LightPosition, LightPositionParams)
from rrl_bench.perturb.dynamics import (JointDamping, JointDampingParams, ObjectFriction, ObjectFrictionParams,
                                        ObjectMass, ObjectMassParams, ObjectSize, ObjectSizeParams)
from rrl_bench.perturb.moving import (CameraJitter, CameraJitterParams, MovingLight, MovingLightParams, MovingObject,
                                      MovingObjectParams)
from rrl_bench.perturb.objects import RandomObject, RandomObjectParams
from rrl_bench.perturb.params import Params
from rrl_bench.perturb.sensors import SensorDropout, SensorDropoutParams, SensorNoise, SensorNoiseParams
from rrl_bench.perturb.textures import Texture, TextureParams
from rrl_bench.perturb.video import MovingBackground, MovingBackgroundParams


FAMILIES = ("visual", "sensor", "dynamics")  # what a kind changes: pixels only, readings only, the physics


@dataclass(frozen=True)
class Kind:
    name: str
    params: type[Params]
    impl: type
    family: str  # one of FAMILIES
    moving: bool = False  # changes every step (impl.on_step), not only at reset
    task_dependent: bool = False  # some tasks lack what it changes: binding it there raises (preflight checks)

    @property
    def visual(self) -> bool:
        return self.family == "visual"


KINDS: dict[str, Kind] = {k.name: k for k in [
    Kind("light_position", LightPositionParams, LightPosition, "visual"),
    Kind("light_direction", LightDirectionParams, LightDirection, "visual"),
    Kind("light_intensity", LightIntensityParams, LightIntensity, "visual"),
    Kind("light_color", LightColorParams, LightColor, "visual"),
    Kind("object_color", ObjectColorParams, ObjectColor, "visual"),
    Kind("random_object", RandomObjectParams, RandomObject, "visual"),
    Kind("camera_pose", CameraPoseParams, CameraPose, "visual"),
    Kind("camera_fov", CameraFovParams, CameraFov, "visual"),
    Kind("texture", TextureParams, Texture, "visual"),
    Kind("moving_light", MovingLightParams, MovingLight, "visual", moving=True),
    Kind("camera_jitter", CameraJitterParams, CameraJitter, "visual", moving=True),
    Kind("moving_object", MovingObjectParams, MovingObject, "visual", moving=True),
    Kind("moving_background", MovingBackgroundParams, MovingBackground, "visual", moving=True, task_dependent=True),
    Kind("sensor_noise", SensorNoiseParams, SensorNoise, "sensor"),
    Kind("sensor_dropout", SensorDropoutParams, SensorDropout, "sensor"),
    Kind("object_mass", ObjectMassParams, ObjectMass, "dynamics"),
    Kind("object_friction", ObjectFrictionParams, ObjectFriction, "dynamics"),
    Kind("joint_damping", JointDampingParams, JointDamping, "dynamics"),
    Kind("object_size", ObjectSizeParams, ObjectSize, "dynamics", task_dependent=True),
]}
