"""What a study leaves in runs/studies/NAME/: trials.csv, history.png, importance.png, TensorBoard
hparams and best.yaml (an experiment that ``harness.train`` accepts)."""

from __future__ import annotations

import datetime
import warnings
from pathlib import Path
from typing import Any

import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.trial import TrialState

from harness.rundir import write_atomic
from harness.study import StudyDef, overrides_for, trial_raw
from harness.yamlio import dump_yaml

FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
warnings.filterwarnings("ignore", category=ExperimentalWarning)  # optuna's matplotlib plots


def write_outputs(study: optuna.Study, study_def: StudyDef, study_dir: Path) -> dict[str, Any] | None:
    """trials.csv, history.png, importance.png, TensorBoard hparams and best.yaml."""
    import matplotlib

    matplotlib.use("Agg")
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
    config = trial_raw(study_def, best.params)
    config["description"] = f"{study_def.method} tuned: study {study.study_name}, trial {best.number}"
    config["paper_score"] = None
    config["group"] = "tuned"
    config["baselines"] = [study_def.base]
    config["provenance"] = {
        "study": study.study_name,
        "trial": best.number,
        "value": round(float(best.value), 3),
        "date": datetime.date.today().isoformat(),
        "study_file": Path(study_def.source).name,
        "params": {k: v for k, v in overrides_for(study_def, best.params).items()},
    }
    write_atomic(study_dir / "best.yaml", dump_yaml(config))
    return {"trial": best.number, "value": best.value}
