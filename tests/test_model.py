"""Tests of estimator.model.resnet, estimator.model.net and estimator.model.checkpoint."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import torch

from estimator.model.checkpoint import (
    CheckpointMeta,
    library_version,
    load_checkpoint,
    load_optimizer_state,
    save_checkpoint,
)
from estimator.model.net import VFTSNet, load_state_dict_compat
from estimator.model.preprocess import PreprocessConfig
from estimator.model.resnet import load_torchvision_resnet18, resnet18

BN_SUFFIXES = ("weight", "bias", "running_mean", "running_var", "num_batches_tracked")


def expected_torchvision_keys() -> list[str]:
    """torchvision resnet18's state_dict keys, written from the architecture rule."""
    keys = ["conv1.weight"] + [f"bn1.{s}" for s in BN_SUFFIXES]
    for stage in range(1, 5):
        for block in range(2):
            p = f"layer{stage}.{block}"
            keys.append(f"{p}.conv1.weight")
            keys += [f"{p}.bn1.{s}" for s in BN_SUFFIXES]
            keys.append(f"{p}.conv2.weight")
            keys += [f"{p}.bn2.{s}" for s in BN_SUFFIXES]
            if stage > 1 and block == 0:
                keys.append(f"{p}.downsample.0.weight")
                keys += [f"{p}.downsample.1.{s}" for s in BN_SUFFIXES]
    return keys + ["fc.weight", "fc.bias"]


def n_params(m: torch.nn.Module) -> int:
    return sum(p.numel() for p in m.parameters())


@pytest.fixture(scope="module")
def net() -> VFTSNet:
    torch.manual_seed(0)
    m = VFTSNet()
    # Non-trivial BatchNorm statistics so that a lost buffer would change the output.
    with torch.no_grad():
        for mod in m.modules():
            if isinstance(mod, torch.nn.BatchNorm2d):
                mod.running_mean.uniform_(-0.1, 0.1)
                mod.running_var.uniform_(0.5, 1.5)
    return m.eval()


@pytest.fixture(scope="module")
def x() -> torch.Tensor:
    return torch.rand(2, 3, 64, 64, generator=torch.Generator().manual_seed(1))


@pytest.fixture()
def meta() -> CheckpointMeta:
    return CheckpointMeta(
        gripper="pneumatic",
        preprocess=PreprocessConfig(gripper="pneumatic", mean=(0.4, 0.5, 0.6), std=(0.2, 0.25, 0.3)),
        dropout=0.0,
        loss_weight_c=9.29,
        target_mean=[0.1, -0.2, 0.3, 0.01, 0.02, -0.03],
        residual_cov=[[float(i == j) * (i + 1) for j in range(6)] for i in range(6)],
        library_version=library_version(),
        step=1234,
        val_loss=0.5,
        config={"lr": 1e-4, "epochs": 20, "splits": ["a", "b"]},
    )


# ---------------------------------------------------------------- resnet


def test_resnet18_matches_torchvision_names_shapes_and_count() -> None:
    r = resnet18()
    sd = r.state_dict()
    assert list(sd) == expected_torchvision_keys()
    assert len(sd) == 122
    assert n_params(r) == 11_689_512  # torchvision's resnet18 count
    assert sd["conv1.weight"].shape == (64, 3, 7, 7)
    assert sd["layer2.0.downsample.0.weight"].shape == (128, 64, 1, 1)
    assert sd["layer4.1.conv2.weight"].shape == (512, 512, 3, 3)
    assert sd["fc.weight"].shape == (1000, 512)
    assert "layer1.0.downsample.0.weight" not in sd
    assert [n for n, _ in r.named_children()] == [
        "conv1", "bn1", "relu", "maxpool", "layer1", "layer2", "layer3", "layer4", "avgpool", "fc"
    ]
    assert r(torch.rand(1, 3, 64, 64)).shape == (1, 1000)


def test_load_torchvision_file_strict(tmp_path: Path) -> None:
    torch.manual_seed(3)
    src = resnet18().eval()
    f = tmp_path / "resnet18-f37072fd.pth"
    torch.save(src.state_dict(), f)
    loaded = load_torchvision_resnet18(f).eval()
    inp = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        assert torch.equal(loaded(inp), src(inp))
    with pytest.raises(FileNotFoundError, match="nope.pth"):
        load_torchvision_resnet18(tmp_path / "nope.pth")
    sd = src.state_dict()
    del sd["layer3.1.bn2.bias"]
    torch.save(sd, tmp_path / "bad.pth")
    with pytest.raises(ValueError, match=r"bad\.pth.*layer3\.1\.bn2\.bias"):
        load_torchvision_resnet18(tmp_path / "bad.pth")


# ---------------------------------------------------------------- VFTSNet


def test_vftsnet_authors_keys_and_param_count() -> None:
    m = VFTSNet()
    sd = m.state_dict()
    assert len(sd) == 122
    assert n_params(m) == 11_179_590
    assert n_params(m) == n_params(resnet18()) - (512 * 1000 + 1000) + (512 * 6 + 6)
    assert sd["conv_layers.0.weight"].shape == (64, 3, 7, 7)
    assert "conv_layers.1.num_batches_tracked" in sd
    assert sd["conv_layers.5.0.downsample.0.weight"].shape == (128, 64, 1, 1)
    assert sd["conv_layers.7.1.bn2.running_var"].shape == (512,)
    assert sd["fc_layers.1.weight"].shape == (6, 512)
    assert sd["fc_layers.1.bias"].shape == (6,)
    assert not any(k.startswith(("conv_layers.2", "conv_layers.3", "conv_layers.8", "fc_layers.0")) for k in sd)
    assert len(m.conv_layers) == 9 and isinstance(m.fc_layers[0], torch.nn.Dropout)
    # Every torchvision key except fc maps one-to-one onto an authors' key.
    tv = {"conv1": 0, "bn1": 1, "layer1": 4, "layer2": 5, "layer3": 6, "layer4": 7}
    mapped = {f"conv_layers.{tv[k.split('.', 1)[0]]}.{k.split('.', 1)[1]}" for k in expected_torchvision_keys() if not k.startswith("fc")}
    assert mapped == {k for k in sd if k.startswith("conv_layers.")}


def test_vftsnet_forward_shape_and_input_checks(net: VFTSNet, x: torch.Tensor) -> None:
    with torch.no_grad():
        y = net(torch.rand(1, 3, 224, 224))
        assert net(x).shape == (2, 6)
    assert y.shape == (1, 6) and y.dtype == torch.float32 and torch.isfinite(y).all()
    with pytest.raises(ValueError, match="4-D"):
        net(x[0])
    with pytest.raises(ValueError, match="3 channels"):
        net(torch.rand(1, 4, 224, 224))
    with pytest.raises(ValueError, match="floating-point"):
        net(torch.zeros(1, 3, 224, 224, dtype=torch.uint8))
    with pytest.raises(ValueError, match="dropout"):
        VFTSNet(dropout=1.0)


@pytest.mark.parametrize("prefix", ["conv_layers.", "conv_layers_1."])
def test_authors_state_dict_file_reproduces_outputs(tmp_path: Path, net: VFTSNet, x: torch.Tensor, prefix: str) -> None:
    sd = {k.replace("conv_layers.", prefix, 1): v for k, v in net.state_dict().items()}
    f = tmp_path / "model_0.pth"
    torch.save(sd, f)
    model, meta = load_checkpoint(f)
    assert not model.training
    assert meta.source == "authors" and meta.gripper == "tendon"
    assert meta.dropout == 0.0 and meta.loss_weight_c == pytest.approx(5.600968717041305)
    assert meta.preprocess == PreprocessConfig(gripper="tendon")
    with torch.no_grad():
        assert torch.equal(model(x), net(x))
    _, meta_p = load_checkpoint(f, gripper="pneumatic")
    assert meta_p.gripper == "pneumatic" and meta_p.dropout == 0.25 and meta_p.preprocess.gripper == "pneumatic"
    assert load_optimizer_state(f) is None


def test_from_torchvision_backbone_features_match(tmp_path: Path) -> None:
    torch.manual_seed(5)
    src = resnet18().eval()
    f = tmp_path / "resnet18-f37072fd.pth"
    torch.save(src.state_dict(), f)
    m = VFTSNet.from_torchvision_backbone(f, dropout=0.25).eval()
    assert m.dropout == 0.25
    inp = torch.rand(2, 3, 96, 96)
    with torch.no_grad():
        assert torch.equal(m.features(inp), src.features(inp))
        assert m(inp).shape == (2, 6)
    assert torch.equal(m.state_dict()["conv_layers.6.1.bn1.running_mean"], src.state_dict()["layer3.1.bn1.running_mean"])
    with pytest.raises(FileNotFoundError, match="missing.pth"):
        VFTSNet.from_torchvision_backbone(tmp_path / "missing.pth")
    torch.save(VFTSNet().state_dict(), tmp_path / "authors.pth")
    with pytest.raises(ValueError, match="authors.pth"):
        VFTSNet.from_torchvision_backbone(tmp_path / "authors.pth")


# ---------------------------------------------------------------- bad files


def test_truncated_file_raises_naming_it(tmp_path: Path, net: VFTSNet) -> None:
    f = tmp_path / "half.pth"
    torch.save(net.state_dict(), f)
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"half\.pth.*not a readable checkpoint"):
        load_checkpoint(f)
    with pytest.raises(ValueError, match=r"half\.pth"):
        load_torchvision_resnet18(f)
    g = tmp_path / "text.pth"
    g.write_text("not a torch file")
    with pytest.raises(ValueError, match=r"text\.pth.*not a readable checkpoint"):
        load_checkpoint(g)


def test_missing_file_raises_naming_it(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="absent.pth"):
        load_checkpoint(tmp_path / "absent.pth")
    with pytest.raises(FileNotFoundError, match="absent.pth"):
        load_optimizer_state(tmp_path / "absent.pth")


def test_wrong_shape_and_missing_key_raise_naming_file(tmp_path: Path, net: VFTSNet) -> None:
    sd = dict(net.state_dict())
    sd["fc_layers.1.weight"] = torch.zeros(7, 512)
    f = tmp_path / "wrong_shape.pth"
    torch.save(sd, f)
    with pytest.raises(ValueError, match=r"wrong_shape\.pth.*fc_layers\.1\.weight.*\(7, 512\).*\(6, 512\)"):
        load_checkpoint(f)

    sd = dict(net.state_dict())
    del sd["conv_layers.4.0.bn1.running_var"]
    sd["extra.weight"] = torch.zeros(1)
    f = tmp_path / "missing_key.pth"
    torch.save(sd, f)
    with pytest.raises(ValueError, match=r"missing_key\.pth.*missing.*conv_layers\.4\.0\.bn1\.running_var.*unexpected.*extra\.weight"):
        load_checkpoint(f)

    with pytest.raises(ValueError, match="tv.pth.*torchvision"):
        load_state_dict_compat(VFTSNet(), resnet18().state_dict(), "tv.pth")


# ---------------------------------------------------------------- checkpoint round trip


def test_checkpoint_round_trip(tmp_path: Path, net: VFTSNet, x: torch.Tensor, meta: CheckpointMeta) -> None:
    net = copy.deepcopy(net)
    opt = torch.optim.Adam(net.fc_layers.parameters(), lr=1e-4)
    net.fc_layers(torch.rand(1, 512)).sum().backward()
    opt.step()
    opt.zero_grad(set_to_none=True)
    net.eval()
    f = tmp_path / "sub" / "ckpt.pt"
    save_checkpoint(f, net, meta, optimizer_state=opt.state_dict())
    assert not (tmp_path / "sub" / "ckpt.pt.tmp").exists()

    raw = torch.load(f, map_location="cpu", weights_only=True)
    assert raw["format"] == "vfts-checkpoint" and raw["format_version"] == 1
    assert set(raw) == {"format", "format_version", "state_dict", "meta", "optimizer"}
    assert raw["meta"]["preprocess"]["mean"] == [0.4, 0.5, 0.6]

    model, meta2 = load_checkpoint(f)
    assert meta2 == meta
    assert meta2.source == "vfts-skills" and meta2.library_version == library_version()
    with torch.no_grad():
        assert torch.equal(model(x), net(x))
    state = load_optimizer_state(f)
    assert state is not None
    assert state["param_groups"][0]["lr"] == 1e-4
    opt2 = torch.optim.Adam(model.fc_layers.parameters(), lr=1.0)
    opt2.load_state_dict(state)
    assert opt2.param_groups[0]["lr"] == 1e-4
    assert torch.equal(opt2.state_dict()["state"][0]["exp_avg"], opt.state_dict()["state"][0]["exp_avg"])

    with pytest.raises(ValueError, match="ckpt.pt.*pneumatic.*tendon"):
        load_checkpoint(f, gripper="tendon")


def test_checkpoint_without_optimizer_and_meta_validation(tmp_path: Path, meta: CheckpointMeta) -> None:
    m = VFTSNet(dropout=0.0)
    f = tmp_path / "c.pt"
    save_checkpoint(f, m, meta)
    assert load_optimizer_state(f) is None
    assert CheckpointMeta.from_dict(meta.to_dict()) == meta
    with pytest.raises(ValueError, match="bogus"):
        CheckpointMeta.from_dict({**meta.to_dict(), "bogus": 1})
    with pytest.raises(ValueError, match="dropout"):
        save_checkpoint(f, VFTSNet(dropout=0.25), meta)
    with pytest.raises(ValueError, match="gripper"):
        CheckpointMeta(
            gripper="tendon", preprocess=PreprocessConfig(gripper="pneumatic"), dropout=0.0, loss_weight_c=None,
            target_mean=None, residual_cov=None, library_version="x",
        )
    assert math.isfinite(float(meta.to_dict()["val_loss"]))  # type: ignore[arg-type]


def test_checkpoint_unknown_format_version(tmp_path: Path, meta: CheckpointMeta) -> None:
    f = tmp_path / "v2.pt"
    torch.save({"format": "vfts-checkpoint", "format_version": 2, "state_dict": {}, "meta": meta.to_dict()}, f)
    with pytest.raises(ValueError, match=r"v2\.pt.*format_version 2"):
        load_checkpoint(f)


def test_a_checkpoint_with_non_finite_weights_is_refused_at_load_naming_the_tensor(tmp_path: Path,
                                                                                   meta: CheckpointMeta) -> None:
    m = VFTSNet(dropout=meta.dropout)
    with torch.no_grad():
        m.fc_layers[-1].weight[0, 3] = float("nan")
        m.conv_layers[1].running_var[2] = float("inf")
    ours, theirs = tmp_path / "ours.pt", tmp_path / "model_7.pth"
    save_checkpoint(ours, m, meta)
    torch.save(m.state_dict(), theirs)  # the authors' plain state_dict
    with pytest.raises(ValueError, match=r"ours\.pt.*tensor 'conv_layers\.1\.running_var' holds 1 non-finite"):
        load_checkpoint(ours)
    with pytest.raises(ValueError, match=r"model_7\.pth.*non-finite value\(s\) \(NaN or inf\)"):
        load_checkpoint(theirs)


def test_non_finite_weights_are_refused_in_the_imagenet_file_and_the_effort_baseline(tmp_path: Path) -> None:
    """The same check guards every file of weights: the ImageNet backbone file (``pretrained``)
    and the Effort Baseline's checkpoint, each naming the tensor and the count."""
    from estimator.model.effort_baseline import EffortMLP, load_effort_checkpoint, save_effort_checkpoint

    tv = resnet18().state_dict()
    tv["layer2.0.bn1.weight"] = tv["layer2.0.bn1.weight"].clone()
    tv["layer2.0.bn1.weight"][:2] = float("nan")
    f = tmp_path / "resnet18.pth"
    torch.save(tv, f)
    with pytest.raises(ValueError, match=r"resnet18\.pth.*tensor 'layer2\.0\.bn1\.weight' holds 2 non-finite value\(s\)"):
        VFTSNet.from_torchvision_backbone(f)
    with pytest.raises(ValueError, match=r"tensor 'layer2\.0\.bn1\.weight' holds 2 non-finite value\(s\) \(NaN or inf\) of 128"):
        load_torchvision_resnet18(f)
    e = EffortMLP()
    with torch.no_grad():
        e.fc_layers[0].bias[1] = float("inf")
    p = save_effort_checkpoint(tmp_path / "effort.pt", e)
    with pytest.raises(ValueError, match=r"effort\.pt.*tensor 'fc_layers\.0\.bias' holds 1 non-finite value\(s\)"):
        load_effort_checkpoint(p)
