"""Config + pipeline example: resolve a config with a preset and --set overrides, run the
pipeline into a run folder, read summary.json and result.npz back.

One number: the ratio of the horn-tip amplitude at 100 V to that at 200 V, from two pipeline
runs of the transducer stage (preset ``fast``, cache off).

Closed form it must match: the transducer model is linear piezoelectricity (DESIGN.md s3),
so every amplitude is proportional to the drive voltage and the ratio is 100/200 = 0.5
exactly (the test allows 1e-9). A ratio of 1 would mean the override never reached the stage.

    python docs/examples/config_and_pipeline.py
"""
import json
import tempfile
from pathlib import Path

from rpud.config import resolve
from rpud.pipeline import run
from rpud.stages import available, params_classes, presets

import transducer


def run_transducer(folder: Path, voltage_v: float) -> Path:
    """``rpud run --preset fast --only transducer --set transducer.drive.voltage_amplitude=V``."""
    stages = available()
    config = resolve(params_classes(stages), preset="fast",
                     sets=[f"transducer.drive.voltage_amplitude={voltage_v}"],
                     stage_presets=presets(stages))
    run(config, stages, folder, only=["transducer"], use_cache=False, quiet=True,
        echo=lambda *a: None)
    return folder


def amplitude_ratio() -> float:
    """tip amplitude at 100 V / tip amplitude at 200 V (the example's one number)."""
    with tempfile.TemporaryDirectory() as tmp:
        low = run_transducer(Path(tmp) / "v100", 100.0)
        high = run_transducer(Path(tmp) / "v200", 200.0)
        # key figures: summary.json (SI, unit in the key name)
        a_low = json.loads((low / "summary.json").read_text())["transducer"]["tip_amplitude_m"]
        # the full result: <stage>/result.npz, loaded by the stage's own Result class
        a_high = transducer.Result.from_npz(high / "transducer" / "result.npz").tip_amplitude_m
    return a_low / a_high


if __name__ == "__main__":
    print(f"tip amplitude ratio 100 V / 200 V: {amplitude_ratio():.12f}")
