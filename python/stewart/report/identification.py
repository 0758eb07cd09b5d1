"""The report's identification section and the fit as a Markdown table, on
:mod:`stewart.identification`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stewart import _core
from stewart.figures.identification import force_figure
from stewart.identification import PAYLOAD_COM, PAYLOAD_MASS, Identification, experiment


def fit_markdown(fit: Identification, truth: _core.Platform | None = None) -> str:
    """The fit as a Markdown table (true values when ``truth`` is given)."""
    head = "| parameter | unit | estimate | std. error |" + (" true |" if truth else "")
    sep = "|---|---|---:|---:|" + ("---:|" if truth else "")
    lines = [head, sep]
    for row in fit.table(truth):
        cells = (
            f"| `{row['name']}` | {row['unit']} | {row['estimate']:.6g} | {row['std_error']:.3g} |"
        )
        if truth is not None:
            cells += f" {row['true']:.6g} |"
        lines.append(cells)
    lines.append("")
    lines.append(
        f"{fit.samples} samples; condition number of the column-scaled W "
        f"{fit.condition_number:.3g}; residual RMS per leg (N) "
        + ", ".join(f"{r:.3g}" for r in fit.residual_rms)
        + f". {fit.method}."
    )
    if fit.merged:
        lines.append("Merged: " + "; ".join(fit.merged) + ".")
    if fit.known:
        lines.append("Known: " + ", ".join(f"{k} = {v:g}" for k, v in fit.known.items()) + ".")
    return "\n".join(lines) + "\n"


def report_section(figures: Path | None = None, *, seed: int = 0) -> tuple[list[str], list[Path]]:
    """The report's identification section: the reference experiment (:func:`experiment`) with
    true, identified and standard error for the payload and the leg, drive and friction
    parameters, and (with ``figures``) measured vs predicted validation forces."""
    ex = experiment(seed=seed, consistent=True)
    fit, truth, prior = ex.fit, ex.truth, ex.prior
    ref = fit.base_of(truth)
    k = {n: i for i, n in enumerate(fit.names)}
    assert ex.excitation is not None
    lines = [
        "## Identification: the payload, legs, drive and friction from a recorded motion",
        "",
        f"The default platform with DC motors carries a {PAYLOAD_MASS:g} kg payload at "
        f"({', '.join(f'{1e3 * c:g}' for c in PAYLOAD_COM)}) mm in T that the nominal model "
        f"does not know. An optimised excitation ({ex.excitation.periods} periods of "
        f"{ex.excitation.period:g} s, five harmonics per pose coordinate, starting and ending "
        f"at rest; condition number of the column-scaled regressor "
        f"{ex.excitation.condition_number:.3g}, against "
        f"{ex.excitation.initial_condition_number:.3g} for its random start) "
        "is run by PD+ on the nominal model, with leg lengths quantized to "
        f"{1e6 * ex.settings['quantization']:g} µm and {100 * ex.settings['force_noise']:g} % "
        "noise on the forces `N k_T i`; rates and accelerations come from the quantized lengths "
        f"({fit.method}). Weighted least squares over the {len(fit.names)} base parameters "
        f"({fit.samples} samples, {ex.timings['identification']:.2f} s), restricted to "
        "physical values (masses and inertias of real bodies, friction ≥ 0): "
        + ("; ".join(fit.constraints) if fit.constraints else "no bound was active")
        + ".",
        "",
        "| quantity | true | identified | std. error |",
        "|---|---:|---:|---:|",
        f"| payload mass (kg) | {PAYLOAD_MASS:g} | {ex.identified_mass:.5f} | "
        f"{ex.mass_std_error:.2g} |",
    ]
    for a, axis in enumerate("xyz"):
        lines.append(
            f"| payload centre of mass {axis} (mm) | {1e3 * PAYLOAD_COM[a]:g} | "
            f"{1e3 * ex.identified_com[a]:.3f} | {1e3 * ex.com_std_error[a]:.2g} |"
        )
    for name, label in [
        ("legs.m2e2", "legs m₂e₂ (kg·m)"),
        ("legs.m1e1", "legs m₁e₁ (kg·m)"),
        ("legs.K0", "legs K₀ (kg·m²)"),
        ("drive.J_r", "reflected rotor inertia J_r (kg)"),
        ("drive.viscous", "viscous c_v + b_r (N·s/m)"),
        ("legs.F_c", "Coulomb F_c (N)"),
    ]:
        i = k[name]
        # A parameter that is zero (no Coulomb friction in the plant, or the fit held at that
        # bound) comes out of the base-parameter map as a round-off residue: print it as 0.
        true, found = (0.0 if abs(x) < 1e-12 else x for x in (ref[i], fit.theta[i]))
        lines.append(f"| {label} | {true:.5g} | {found:.5g} | {fit.std_errors[i]:.2g} |")
    com_err = 1e3 * float(np.linalg.norm(ex.identified_com - ex.payload_com))
    ratio = ex.validation_rms / ex.noise
    lines += [
        "",
        f"The payload's mass is off by {100 * (ex.identified_mass / PAYLOAD_MASS - 1):+.3f} %, "
        f"its centre of mass by {com_err:.2f} mm. On a different motion (the multi-sine "
        "reference of the adaptive law, 5 s), the identified model predicts the measured forces "
        f"to an RMS of {ex.validation_rms.min():.4f}–{ex.validation_rms.max():.4f} N per leg, "
        f"{ratio.min():.2f}–{ratio.max():.2f}× the force noise. The upper leg bodies act as "
        "point masses at the platform joints, so `m₂` is merged into the platform's mass and "
        "inertia (the platform's identified `m` is `m + 6 m₂`; the payload is its difference "
        "from the nominal). The sampled currents are instants of a current that ripples within "
        "each tick, which biases the viscous coefficient by a few per cent (many standard "
        "errors): the standard errors count the noise, not that bias. docs/identification.md "
        "has the details and the commands.",
        "",
    ]
    files: list[Path] = []
    if figures is not None:
        figures.mkdir(parents=True, exist_ok=True)
        pred = fit.predict(prior, ex.validation)
        path = force_figure(
            ex.validation,
            pred,
            figures / "identification_validation.png",
            "validation: measured (filtered) and predicted leg forces",
        )
        files.append(path)
        lines += [
            f"![Measured and predicted leg forces on the validation motion](figures/{path.name})",
            "",
            "*Validation: measured and predicted leg forces, and their difference*",
            "",
        ]
    return lines, files
