"""Loading model.zip runs no pickled code: every serialised entry is built from the run's config."""

from __future__ import annotations

import base64
import json
import zipfile
from pathlib import Path

import cloudpickle
import pytest
import torch as th

from custom_policies import PaperDQN
from harness.config.experiment import list_experiments, load_experiment
from harness.core.errors import HarnessError
from harness.training.evaluate import evaluate
from harness.training.safe_load import BUILDERS, load_model, serialized_entries
from harness.training.train import train
from tests.conftest import build


class Payload:
    """Unpickling this writes a marker file: the side effect the tests look for."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({str(self.marker)!r}, 'w').write('ran')",))


def rewrite_data(path: Path, change) -> None:
    """Rewrite the zip's ``data`` JSON entry with ``change(data)``, keeping every other member."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    change(data)
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


def pickled(obj: object) -> dict[str, str]:
    return {":type:": "<class 'object'>", ":serialized:": base64.b64encode(cloudpickle.dumps(obj)).decode()}


@pytest.fixture
def trained(tmp_path) -> Path:
    config = load_experiment("dqn-initial", ["policy.net_arch=[16]", "budget.episodes=3", "test.episodes=2"])
    return train(config, 0, tmp_path / "run", progress_bar=False)


@pytest.mark.parametrize("experiment", [n for n in list_experiments() if n != "cnn-dqn"])
def test_every_harness_model_loads_with_only_built_entries(tmp_path, experiment):
    model = build(experiment)
    model.save(tmp_path / "model.zip")
    assert set(serialized_entries(tmp_path / "model.zip")) <= set(BUILDERS)
    loaded = load_model(load_experiment(experiment), tmp_path / "model.zip")
    ours, saved = loaded.policy.state_dict(), model.policy.state_dict()
    assert all(th.equal(ours[key], saved[key]) for key in saved)
    assert type(loaded.policy) is type(model.policy)


def test_an_unknown_serialised_entry_is_refused_and_never_runs(trained, tmp_path):
    marker = tmp_path / "pwned"
    rewrite_data(trained / "model.zip", lambda data: data.update(evil=pickled(Payload(marker))))
    with pytest.raises(HarnessError, match=r"serialised entry the harness does not build \(evil\)"):
        evaluate(trained)
    assert not marker.exists()


def test_a_payload_in_a_known_entry_is_replaced_unread(trained, tmp_path):
    marker = tmp_path / "pwned"
    rewrite_data(trained / "model.zip", lambda data: data.update(policy_class=pickled(Payload(marker))))
    assert evaluate(trained)["episodes"] == 2
    assert not marker.exists()


def test_plain_sb3_load_still_opens_harness_models(trained):
    model = PaperDQN.load(trained / "model.zip")
    assert model.target_mode == "online"


def test_a_corrupted_model_file_is_one_clear_error(trained):
    path = trained / "model.zip"
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(HarnessError, match="not a readable SB3 model file"):
        evaluate(trained)
