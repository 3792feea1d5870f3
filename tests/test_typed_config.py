"""Tests of robot_io.util.config and of every config class that uses it."""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Mapping

import numpy as np
import pytest
import yaml

from controllers.guarded import GuardedMoveConfig, SlowDown, StopCondition
from controllers.effort_check import EffortCheckConfig
from controllers.plausibility import FrozenConfig
from controllers.safety_config import SafetyConfig
from controllers.wiping import LimbWipingConfig, WipingConfig
from estimator.training.config import JitterConfig, TrainConfig
from estimator.deployment.filtering import KalmanConfig
from estimator.model.image_check_config import ImageCheckConfig
from estimator.deployment.live import LiveConfig
from estimator.model.preprocess import PreprocessConfig
from estimator.synthetic.config import SynthConfig
from robot_io.util import config as typed_config
from robot_io.util import field_checks
from robot_io.netft import NetFTConfig
from robot_io.stretch import StretchBodyConfig
from robot_io.sim.mock_config import MockConfig
from robot_io.sim.camera import SimCameraConfig
from robot_io.sim.sensor import SimSensorConfig
from robot_io.util.config import ConfigBase, ConfigError, check_fields, from_dict, load_yaml, to_dict
from robot_io.sim.scene import LimbConfig, SceneConfig
from skills import CoverConfig, GraspConfig
from skills.harness.trials import TrialSettings
from skills.limb_config import CleaningConfig

#: One instance of every config class (the defaults where every field has one).
EXAMPLES: dict[str, Callable[[], Any]] = {
    "LimbConfig": lambda: LimbConfig("arm", (0.5, -0.5), (0.3, -0.5), 0.04, 0.03),
    "SceneConfig": SceneConfig,
    "SimCameraConfig": SimCameraConfig,
    "SimSensorConfig": SimSensorConfig,
    "MockConfig": MockConfig,
    "SafetyConfig": SafetyConfig,
    "FrozenConfig": FrozenConfig,
    "EffortCheckConfig": EffortCheckConfig,
    "StopCondition": lambda: StopCondition(force_axis="z", force_threshold=3.0, effort=("lift_effort", 5.0)),
    "SlowDown": lambda: SlowDown(threshold=1.0, speed=0.005),
    "GuardedMoveConfig": lambda: GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0),
                                                   slow_down=SlowDown(threshold=1.0, speed=0.005), tare=True,
                                                   retract=0.01, max_jerk=3.0),
    "GraspConfig": lambda: GraspConfig(confirm_s=0.5),
    "CoverConfig": CoverConfig,
    "WipingConfig": lambda: WipingConfig(normal_prior=(0.0, 0.0, 1.0), wrist={"wrist_pitch": -0.5}),
    "LimbWipingConfig": lambda: LimbWipingConfig(normal_prior=(0.0, 0.0, 1.0), wrist={"wrist_pitch": -0.5}),
    "CleaningConfig": lambda: CleaningConfig(wiping=LimbWipingConfig(contact_force=4.0), hover=0.04),
    "JitterConfig": JitterConfig,
    "TrainConfig": lambda: TrainConfig(data_roots=["data/a"], preprocess={"mean": [0.5, 0.5, 0.5], "std": [1, 1, 1]}),
    "PreprocessConfig": lambda: PreprocessConfig(mean=(0.4, 0.5, 0.6), std=(0.2, 0.2, 0.2)),
    "LiveConfig": LiveConfig,
    "KalmanConfig": KalmanConfig,
    "ImageCheckConfig": ImageCheckConfig,
    "SynthConfig": SynthConfig,
    "TrialSettings": TrialSettings,
    "NetFTConfig": NetFTConfig,
    "StretchBodyConfig": StretchBodyConfig,
}


def _same(a: Any, b: Any) -> bool:
    """Equal configs; those holding numpy arrays (KalmanConfig) compare by their plain data."""
    return type(a) is type(b) and to_dict(a) == to_dict(b)


@pytest.fixture(params=sorted(EXAMPLES))
def example(request: pytest.FixtureRequest) -> Any:
    return EXAMPLES[request.param]()


def test_every_config_class_is_typed() -> None:
    for make in EXAMPLES.values():
        assert isinstance(make(), ConfigBase)


def test_dict_round_trip(example: Any) -> None:
    cls = type(example)
    back = cls.from_dict(example.to_dict())
    assert _same(back, example)
    if cls is not KalmanConfig:  # its measurement_cov is an array: == is elementwise
        assert back == example


def test_yaml_round_trip(example: Any, tmp_path: Path) -> None:
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(example.to_dict(), sort_keys=False), encoding="utf-8")
    back = type(example).from_yaml(p)
    assert _same(back, example)
    assert _same(load_yaml(type(example), p), back)


def test_unknown_key_is_refused_naming_it(example: Any) -> None:
    cls = type(example)
    with pytest.raises(ConfigError, match=rf"unknown {cls.__name__} keys: \['bogus_key'\].*valid keys: "):
        cls.from_dict({**example.to_dict(), "bogus_key": 1})


def test_a_close_key_gets_a_hint() -> None:
    with pytest.raises(ConfigError, match=r"did you mean 'force_limit' for 'force_limt'\?"):
        SafetyConfig.from_dict({"force_limt": 20.0})


def test_wrong_type_is_refused_naming_the_field(example: Any) -> None:
    cls = type(example)
    checked = [name for name, _ in field_checks._spec(cls).checks]
    assert checked  # every class has typed fields
    for name in checked:
        with pytest.raises(ConfigError, match=rf"^{cls.__name__}\.{name}(\[.*\])?: expected .*, got <object object"):
            dataclasses.replace(example, **{name: object()})


def test_the_message_names_class_field_type_unit_and_value() -> None:
    with pytest.raises(ConfigError) as err:
        SafetyConfig(force_limit="abc")  # type: ignore[arg-type]
    assert str(err.value) == "SafetyConfig.force_limit: expected a finite float in N, got 'abc' (str)"
    with pytest.raises(ValueError, match=r"^SceneConfig.marker_cells_s: expected an int, got 2.0 \(float\)$"):
        SceneConfig(marker_cells_s=2.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^StopCondition.debounce: expected an int, got True \(bool\)$"):
        StopCondition(force_axis="z", force_threshold=1.0, debounce=True)
    with pytest.raises(ConfigError, match=r"^WipingConfig.normal_prior: expected a tuple of 3 finite floats or None"):
        WipingConfig(normal_prior=(0.0, 1.0))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^SimSensorConfig.force_std\[2\]: expected a finite float, got inf"):
        SimSensorConfig(force_std=(1.0, 1.0, math.inf))


def test_nested_dataclasses_are_built_from_mappings() -> None:
    safety = SafetyConfig.from_dict({"frozen": {"window": 0.1}, "effort_check": None,
                                     "joint_limits": {"lift": [0.2, 1.0]}})
    assert safety.frozen == FrozenConfig(window=0.1) and safety.effort_check is None
    assert safety.joint_limits == {"lift": (0.2, 1.0)}  # lists become tuples
    scene = SceneConfig.from_dict({"limbs": [{"name": "arm", "start": [0.5, -0.5], "end": [0.3, -0.5],
                                              "radius_start": 0.04, "radius_end": 0.03}]})
    assert scene.limbs == (LimbConfig("arm", (0.5, -0.5), (0.3, -0.5), 0.04, 0.03),)
    assert MockConfig.from_dict({"camera": {"environment": "kitchen"}}).camera == SimCameraConfig(environment="kitchen")
    assert TrainConfig.from_dict({"jitter": {"hue": 0.0, "brightness": 0.2}}).jitter == JitterConfig(brightness=0.2)
    # a nested error names the path to it
    with pytest.raises(ConfigError, match=r"^SafetyConfig.frozen: unknown FrozenConfig keys: \['windw'\] "
                                          r"\(did you mean 'window' for 'windw'\?\)"):
        SafetyConfig.from_dict({"frozen": {"windw": 0.1}})
    with pytest.raises(ConfigError, match=r"^SceneConfig.limbs\[0\]: LimbConfig.radius_end: expected a finite float"):
        SceneConfig.from_dict({"limbs": [{"name": "arm", "start": [0.5, -0.5], "end": [0.3, -0.5],
                                          "radius_start": 0.04, "radius_end": "thin"}]})


def test_existing_from_dict_inputs_still_load() -> None:
    """What checkpoints and logs hold: lists for tuples, missing keys for defaults."""
    assert PreprocessConfig.from_dict({"gripper": "pneumatic", "mean": [1, 2, 3], "std": [1, 1, 2]}).mean == (1.0, 2.0, 3.0)
    assert WipingConfig.from_dict({"normal_prior": [0, 0, 2], "wrist": {"wrist_yaw": 0}}).normal_prior == (0.0, 0.0, 1.0)
    assert SimCameraConfig.from_dict({"jpeg_quality": 90, "variant": np.int64(2)}).variant == 2
    assert SynthConfig.from_dict({"test_environments": ["kitchen"]}).test_environments == ("kitchen",)
    assert StopCondition.from_dict(StopCondition(magnitude_threshold=5.0).to_dict()).magnitude_threshold == 5.0
    assert LiveConfig.from_dict({"residual_cov": np.eye(6).tolist()}).residual_cov.shape == (6, 6)  # type: ignore[union-attr]


def test_to_dict_is_plain_data(example: Any) -> None:
    def plain(x: Any) -> bool:
        if isinstance(x, dict):
            return all(isinstance(k, str) and plain(v) for k, v in x.items())
        if isinstance(x, list):
            return all(plain(v) for v in x)
        return x is None or type(x) in (bool, int, float, str)

    assert plain(example.to_dict())


# ------------------------------------------------------------------------------ the loader
def test_load_yaml_refuses_a_missing_file_or_a_folder(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="SceneConfig file not found: .*missing.yaml"):
        SceneConfig.from_yaml(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="is not a file"):
        SceneConfig.from_yaml(tmp_path)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("force_limit: 20\nfrozen: {window: 0.1\nforce_window: 2\n", r"bad.yaml', line 3, column 1\d*: not valid YAML"),
        ("- 1\n- 2\n", r"bad.yaml' must hold a mapping of keys to values, got list"),
        ("17\n", r"bad.yaml' must hold a mapping of keys to values, got int"),
        ("force_limit: 20\nforce_windw: 2\n", r"bad.yaml: unknown SafetyConfig keys: \['force_windw'\]"),
        ("force_limit: lots\n", r"bad.yaml: SafetyConfig.force_limit: expected a finite float in N, got 'lots'"),
    ],
)
def test_load_yaml_errors_name_the_file(tmp_path: Path, text: str, message: str) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=message):
        SafetyConfig.from_yaml(p)


def test_an_empty_file_gives_the_defaults(tmp_path: Path) -> None:
    p = tmp_path / "empty.yaml"
    p.write_text("# nothing set\n", encoding="utf-8")
    assert SafetyConfig.from_yaml(p) == SafetyConfig()


def test_yaml_exponents_without_a_dot_are_floats(tmp_path: Path) -> None:
    p = tmp_path / "w.yaml"
    p.write_text("gain: 2e-4\nintegral_gain: 1E-5\n", encoding="utf-8")
    cfg = WipingConfig.from_yaml(p)
    assert (cfg.gain, cfg.integral_gain) == (2e-4, 1e-5)


def test_range_checks_still_raise_their_messages(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text("bed_height: 3.0\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"SceneConfig.bed_height = 3 is outside what the simulator represents"):
        SceneConfig.from_yaml(p)


# -------------------------------------------------------------------------- check_fields
class Colour(enum.Enum):
    RED = "red"
    GREEN = "green"


@dataclass(frozen=True)
class Inner(ConfigBase):
    k: float = 1.0

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class Everything(ConfigBase):
    """One field of each supported annotation."""

    f: float = 0.0
    i: int = 0
    b: bool = False
    s: str = ""
    maybe: float | None = None
    lit: Literal["a", "b"] = "a"
    colour: Colour = Colour.RED
    many: tuple[float, ...] = ()
    pair: tuple[int, int] = (1, 2)
    named: tuple[str, float] = ("x", 1.0)
    weights: Mapping[str, float] = field(default_factory=dict)
    table: dict[str, Any] = field(default_factory=dict)
    names: list[str] = field(default_factory=list)
    inner: Inner = field(default_factory=Inner)
    inners: tuple[Inner, ...] = ()
    path: Path = Path(".")
    array: np.ndarray | None = None
    anything: Any = None
    limit: float = field(default=math.inf, metadata={"allow_inf": True, "unit": "s"})

    def __post_init__(self) -> None:
        check_fields(self)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"f": True}, r"Everything.f: expected a finite float, got True \(bool\)"),
        ({"f": "1"}, r"Everything.f: expected a finite float, got '1' \(str\)"),
        ({"f": math.nan}, r"Everything.f: expected a finite float, got nan"),
        ({"f": -math.inf}, r"Everything.f: expected a finite float, got -inf"),
        ({"limit": math.nan}, r"Everything.limit: expected a float in s, got nan"),
        ({"i": 1.0}, r"Everything.i: expected an int, got 1.0 \(float\)"),
        ({"i": False}, r"Everything.i: expected an int, got False \(bool\)"),
        ({"b": 1}, r"Everything.b: expected true or false, got 1 \(int\)"),
        ({"s": 3}, r"Everything.s: expected a str, got 3"),
        ({"maybe": "x"}, r"Everything.maybe: expected a finite float or None, got 'x'"),
        ({"lit": "c"}, r"Everything.lit: expected one of 'a', 'b', got 'c'"),
        ({"colour": "blue"}, r"Everything.colour: expected one of 'red', 'green', got 'blue'"),
        ({"many": [1.0, "2"]}, r"Everything.many\[1\]: expected a finite float, got '2'"),
        ({"many": "12"}, r"Everything.many: expected a tuple of finite floats, got '12'"),
        ({"pair": (1, 2, 3)}, r"Everything.pair: expected a tuple of 2 ints, got \(1, 2, 3\)"),
        ({"named": (1.0, "x")}, r"Everything.named\[0\]: expected a str, got 1.0"),
        ({"weights": {"a": None}}, r"Everything.weights\['a'\]: expected a finite float, got None"),
        ({"weights": {1: 1.0}}, r"Everything.weights\[1\]: expected a str, got 1"),
        ({"table": [1]}, r"Everything.table: expected a mapping of str to value, got \[1\]"),
        ({"names": ["a", 2]}, r"Everything.names\[1\]: expected a str, got 2"),
        ({"inner": 3}, r"Everything.inner: expected an Inner \(or a mapping of its fields\), got 3"),
        ({"inner": {"q": 1}}, r"Everything.inner: unknown Inner keys: \['q'\]"),
        ({"inners": [{"k": "x"}]}, r"Everything.inners\[0\]: Inner.k: expected a finite float, got 'x'"),
        ({"path": 3}, r"Everything.path: expected a path, got 3"),
        ({"array": [[1, 2], [3]]}, r"Everything.array: expected a numpy array \(or a nested list of numbers\) or None"),
    ],
)
def test_check_fields_refuses(changes: dict, message: str) -> None:
    with pytest.raises(ConfigError, match="^" + message):
        Everything(**changes)


def test_check_fields_accepts_and_converts() -> None:
    e = Everything(f=2, i=np.int64(3), b=np.bool_(True), maybe=1.5, lit="b", colour="green", many=[1, 2.5],
                   pair=np.array([3, 4]), named=["y", 2], weights={"a": 1}, names=("p", "q"), inner={"k": 2.0},
                   inners=[{"k": 3.0}, Inner()], path="some/where", array=[[1.0, 0.0], [0.0, 1.0]], anything=object(),
                   limit=-math.inf)
    assert e.f == 2 and type(e.f) is int  # a float field keeps an int as given (no numerical change)
    assert e.i == 3 and type(e.i) is int and e.b is True
    assert e.colour is Colour.GREEN and Everything(colour="RED").colour is Colour.RED  # value or name
    assert e.many == (1, 2.5) and e.pair == (3, 4) and e.named == ("y", 2) and e.names == ["p", "q"]
    assert e.inner == Inner(2.0) and e.inners == (Inner(3.0), Inner()) and e.path == Path("some/where")
    assert isinstance(e.array, np.ndarray) and e.array.dtype == np.float64
    assert e.limit == -math.inf
    d = to_dict(dataclasses.replace(e, anything=None))
    assert d["colour"] == "green" and d["path"] == "some/where" and d["inners"] == [{"k": 3.0}, {"k": 1.0}]
    assert from_dict(Everything, d).inners == e.inners


def test_unchanged_values_keep_their_identity() -> None:
    weights = {"a": 1.0}
    many = (1.0, 2.0)
    e = Everything(weights=weights, many=many)
    assert e.weights is weights and e.many is many


def test_hints_are_resolved_once_per_class(monkeypatch: pytest.MonkeyPatch) -> None:
    Everything()  # compiled and cached
    monkeypatch.setattr(field_checks, "get_type_hints", lambda *a, **k: pytest.fail("hints resolved again"))
    Everything(f=1.0)
    StopCondition(force_axis="z", force_threshold=2.0)
    assert Everything in field_checks._SPECS


def test_an_unsupported_annotation_is_a_clear_error() -> None:
    @dataclass
    class Odd:
        tags: set[int] = field(default_factory=set)

    with pytest.raises(TypeError, match="cannot check the annotation"):
        check_fields(Odd())


def test_the_examples_in_the_docs_load() -> None:
    """Every ```yaml block of docs/configuration.md whose first line names a class loads."""
    import re

    from skills.harness.trials import TrialsConfig

    classes = {"SceneConfig": SceneConfig, "SimSensorConfig": SimSensorConfig, "SafetyConfig": SafetyConfig,
               "WipingConfig": WipingConfig, "TrialsConfig": TrialsConfig, "GuardedMoveConfig": GuardedMoveConfig,
               "GraspConfig": GraspConfig}
    text = (Path(__file__).resolve().parents[1] / "docs" / "configuration.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```yaml\n# (\w+)\n(.*?)```", text, flags=re.S)
    assert sorted(name for name, _ in blocks) == sorted(classes)
    loaded = {name: classes[name].from_dict(typed_config.yaml_load(body), where=f"docs ({name})")
              for name, body in blocks}
    assert loaded["SceneConfig"].bed_height == 0.65 and loaded["SceneConfig"].limbs[0].name == "forearm"
    assert loaded["SimSensorConfig"].latency_frames == 3
    assert loaded["SafetyConfig"].frozen.spread == 0.05 and loaded["SafetyConfig"].effort_check is None
    assert loaded["WipingConfig"].gain == 2e-4 and loaded["WipingConfig"].wrist == {"wrist_pitch": -0.8}
    assert loaded["TrialsConfig"].noise_scale == 2.0 and loaded["TrialsConfig"].gripper is None
    assert loaded["GuardedMoveConfig"].stop.force_threshold == 3.0 and loaded["GuardedMoveConfig"].slow_down.speed == 0.01
    assert loaded["GraspConfig"].confirm_s == 2.0 and loaded["GraspConfig"].slow_down.speed == 0.005
