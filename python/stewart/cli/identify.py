"""``stewart identify``: the inertial, drive and friction parameters identified from a recorded
run, a scenario or the reference excitation (docs/identification.md), on
:mod:`stewart.identification`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.figures.identification import estimate_figure, force_figure
from stewart.identification import experiment, identify, record_from_result
from stewart.report.identification import fit_markdown


def identify_command(args: Any) -> int:
    """``stewart identify``: writes ``identified.toml``, ``fit.json``, ``fit.md`` and
    ``forces.png`` (measured vs predicted) into ``--out``."""
    from stewart.results import SimulationResult, load

    target = str(args.target)
    prior = None if args.prior is None else _core.Platform.from_toml(args.prior)
    noise = args.force_noise
    truth = None
    lines: list[str] = []
    if target == "excitation":
        out = Path("out/identify_excitation") if args.out is None else args.out
        ex = experiment(
            actuator=args.actuator or "dc_motor_ball_screw",
            duration=args.duration,
            force_noise=0.005 if noise is None else noise,
            cutoff=args.cutoff,
            seed=args.seed,
            consistent=args.consistent,
            prior=prior,
        )
        fit, rec, truth, prior = ex.fit, ex.validation, ex.truth, ex.prior
        fit_record = ex.record
        lines += [
            f"Excitation: {ex.settings['duration']:g} s, condition number "
            f"{ex.excitation.condition_number if ex.excitation else float('nan'):.3g} "
            f"(random start {ex.excitation.initial_condition_number if ex.excitation else 0:.3g}).",
            f"Payload mass: true {ex.payload_mass:g} kg, identified {ex.identified_mass:.5g} kg "
            f"({100 * (ex.identified_mass / ex.payload_mass - 1):+.3f} %).",
            "Payload centre of mass (mm): true "
            + ", ".join(f"{1e3 * c:.3f}" for c in ex.payload_com)
            + "; identified "
            + ", ".join(f"{1e3 * c:.3f}" for c in ex.identified_com)
            + f" (error {1e3 * float(np.linalg.norm(ex.identified_com - ex.payload_com)):.3f} mm).",
            "Validation (the multi-sine, 5 s): predicted − measured force RMS per leg (N) "
            + ", ".join(f"{r:.4f}" for r in ex.validation_rms)
            + "; force noise "
            + ", ".join(f"{r:.4f}" for r in ex.noise)
            + ".",
            f"Identification took {ex.timings['identification']:.3f} s.",
        ]
    else:
        path = Path(target)
        if path.suffix == ".npz" and path.exists():
            result: SimulationResult = load(path)
            out = Path("out") / f"identify_{path.stem}" if args.out is None else args.out
            if prior is None:
                prior = _core.Platform.from_dict(result.metadata["platform"])
            plant = _core.Platform.from_dict(result.metadata["platform"])
        else:
            from stewart.scenarios import load_scenario

            scenario = load_scenario(target)
            out = Path("out") / f"identify_{scenario.name}" if args.out is None else args.out
            result = scenario.run()
            plant = scenario.platform
            if prior is None:
                model = getattr(scenario, "model", None)
                prior = model if model is not None else scenario.platform
            truth = plant
        rec = record_from_result(
            result,
            plant,
            lengths=args.lengths,
            force_noise=0.0 if noise is None else noise,
            seed=args.seed,
            cutoff=args.cutoff,
        )
        fit = identify(rec, prior, consistent=args.consistent)
        fit_record = rec
    out.mkdir(parents=True, exist_ok=True)
    fit.save(out / "fit.json")
    model = fit.platform
    if model is None:
        # The linear estimate is not physical: the parameter file holds the physically
        # consistent fit of the same record (the fit's own table stays the linear one).
        consistent = identify(fit_record, prior, consistent=True)
        model = consistent.require_platform()
        lines.append(
            f"The linear estimate is not physical ({fit.problem}); identified.toml holds the "
            "physically consistent fit of the same record ("
            + ("; ".join(consistent.constraints) or "no bound active")
            + ")."
        )
        consistent.save(out / "fit_consistent.json")
    elif fit.consistent and fit.constraints:
        lines.append("Physically consistent fit: " + "; ".join(fit.constraints) + ".")
    model.to_toml(out / "identified.toml")
    text = "# Identification\n\n" + fit_markdown(fit, truth) + "\n" + "\n\n".join(lines) + "\n"
    if not args.no_figures:
        pred = fit.predict(prior, rec)
        force_figure(rec, pred, out / "forces.png", "measured and predicted leg forces")
        text += "\n![measured and predicted leg forces](forces.png)\n"
        if target != "excitation" and "theta_hat" in result.arrays:
            full = model.parameters()
            estimate_figure(result, out / "estimates.png", identified=full, truth=truth)
            text += (
                "\n![the adaptive law's estimates over time, against the offline fit]"
                "(estimates.png)\n"
            )
    (out / "fit.md").write_text(text)
    print(f"stewart: wrote {out}/fit.md and identified.toml")
    return 0
