"""What a study leaves in runs/studies/NAME/: trials.csv, history.png, importance.png, TensorBoard
hparams and best.yaml (an experiment that ``harness.train`` accepts)."""

from __future__ import annotations

import datetime
import warnings
from pathlib import Path
from typing import Any

import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.trial import FrozenTrial, TrialState

from harness.core.yamlio import dump_yaml
from harness.runfolder.status import write_atomic
from harness.tuning.study import StudyDef, overrides_for, trial_raw

FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
warnings.filterwarnings("ignore", category=ExperimentalWarning)  # optuna's matplotlib plots


def preload() -> None:
    """Import what :func:`write_outputs` needs (matplotlib, its pyplot, TensorBoard's writer: about
    1.2 s on this project's CPUs), e.g. on the core a finished worker left idle while the last
    trial still runs, so the study's outputs follow its last trial sooner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot
    import optuna.visualization.matplotlib  # noqa: F401
    from torch.utils.tensorboard import SummaryWriter  # noqa: F401


def write_outputs(study: optuna.Study, study_def: StudyDef, study_dir: Path) -> dict[str, Any] | None:
    """trials.csv, history.png, importance.png, TensorBoard hparams and best.yaml."""
    preload()
    import matplotlib.pyplot as plt
    from torch.utils.tensorboard import SummaryWriter

    study_dir.mkdir(parents=True, exist_ok=True)  # on Ray the workers wrote their trial folders elsewhere
    write_atomic(study_dir / "trials.csv", study.trials_dataframe().to_csv(index=False))
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    with SummaryWriter(str(study_dir / "tensorboard")) as writer:
        for trial in study.get_trials(deepcopy=False, states=FINISHED):
            value = (
                trial.value if trial.value is not None else max(trial.intermediate_values.values(), default=0)
            )
            hparams = {
                k: v if isinstance(v, (int, float, str, bool)) else str(v) for k, v in trial.params.items()
            }
            writer.add_hparams(hparams, {"hparam/objective": value}, run_name=f"trial-{trial.number}")
    if not complete:
        return None
    optuna.visualization.matplotlib.plot_optimization_history(study)
    plt.savefig(study_dir / "history.png", dpi=110, bbox_inches="tight")
    plt.close("all")
    if len(complete) >= 2 and len({str(t.params) for t in complete}) >= 2:
        optuna.visualization.matplotlib.plot_param_importances(study)
        plt.savefig(study_dir / "importance.png", dpi=110, bbox_inches="tight")
        plt.close("all")
    best = study.best_trial
    assert best.value is not None, "a complete trial has a value"
    if not (study_dir / "validation.md").is_file():  # a validated choice (harness.tuning.validation) stands
        write_atomic(study_dir / "best.yaml", dump_yaml(tuned_experiment(study, study_def, best)))
    return {"trial": best.number, "value": best.value}


def tuned_experiment(
    study: optuna.Study, study_def: StudyDef, trial: FrozenTrial, validation: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The experiment YAML mapping of ``trial``: the tuned group, its baselines and its provenance.

    :param validation: the validation stage's record of this trial (seeds, test means), if any.
    """
    config = trial_raw(study_def, trial.params)
    config["description"] = f"{study_def.method} tuned: study {study.study_name}, trial {trial.number}"
    config["paper_score"] = None
    config["group"] = "tuned"
    zoo = [study_def.zoo] if study_def.zoo not in (None, study_def.base) else []  # qrdqn: base is the zoo row
    config["baselines"] = [study_def.base, *zoo]
    provenance: dict[str, Any] = {
        "study": study.study_name,
        "trial": trial.number,
        "value": round(float(trial.value or 0.0), 3),
        "date": datetime.date.today().isoformat(),
        "study_file": Path(study_def.source).name,
        "params": {k: v for k, v in overrides_for(study_def, trial.params).items()},
    }
    if "seed_values" in trial.user_attrs:
        provenance["trial_seeds"] = trial.user_attrs.get("seeds")
        provenance["trial_seed_values"] = trial.user_attrs["seed_values"]
    if validation is not None:
        provenance["validation"] = validation
    config["provenance"] = provenance
    return config
