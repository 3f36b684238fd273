"""Generate ``slip_gym/slip/_dop853.py``: the DOP853 stance step unrolled into scalars.

The 8th-order Dormand-Prince tableau (Hairer's coefficients, as shipped by scipy) is
written out term by term, zero coefficients dropped, so numba/LLVM sees straight-line
scalar code (about 2x faster than looping over the tableau arrays). The stance ODE is
second order, p'' = a(p), so each stage's position derivative is the stage velocity
and only the acceleration is evaluated.

Two models share the tableau: the planar stance (x forward, y up) and the spatial one
(x forward, y to the left, z up). Their arithmetic is term for term the same, so with
y = vy = 0 the spatial step reproduces the planar one bit for bit.

    python tools/generate_dop853_kernel.py   # rewrites slip_gym/slip/_dop853.py
"""

from __future__ import annotations

from pathlib import Path

from scipy.integrate._ivp import dop853_coefficients as dop

OUT = Path(__file__).resolve().parents[1] / "slip_gym" / "slip" / "_dop853.py"
NS = 12

#: (position names, velocity names, stage position, stage velocity, acceleration) per model;
#: gravity acts on the last coordinate.
_PLANAR = (("x", "y"), ("vx", "vy"), ("X", "Y"), ("U", "V"), ("AX", "AY"))
_SPATIAL = (("x", "y", "z"), ("vx", "vy", "vz"), ("X", "Y", "Z"), ("U", "V", "W"),
            ("AX", "AY", "AZ"))


def _sum(terms: list[tuple[float, str]], indent: str) -> str:
    terms = [(c, name) for c, name in terms if c != 0.0]
    if not terms:
        return "0.0"
    lines, line = [], ""
    for i, (c, name) in enumerate(terms):
        sign = "-" if c < 0 else "+"
        if i == 0:
            piece = f"{'-' if c < 0 else ''}{abs(c)!r} * {name}"
        else:
            piece = f" {sign} {abs(c)!r} * {name}"
        if line and len(indent) + 12 + len(line) + len(piece) > 92:
            lines.append(line)
            line = piece.lstrip()
        else:
            line += piece
    lines.append(line)
    if len(lines) == 1:
        return lines[0] if len(terms) == 1 else f"({lines[0]})"
    return "(\n" + "".join(f"{indent}    {ln}\n" for ln in lines) + f"{indent})"


def _stance_step(name: str, model: tuple, doc: list[str]) -> list[str]:
    pos, vel, P, U, A = model
    A_, B = dop.A, dop.B
    ind = "    "
    args = ", ".join(pos + vel)
    out = ["", "", "@nb.njit(cache=True)", f"def {name}({args}, h, kc, l0, g):", *doc]
    for s in range(NS):
        if s == 0:
            out += [f"{ind}{', '.join(f'{c}0' for c in P + U)} = {args}"]
        else:
            for comp, base, src in zip(P + U, pos + vel, U + A, strict=True):
                terms = [(float(A_[s, j]), f"{src}{j}") for j in range(s)]
                out.append(f"{ind}{comp}{s} = {base} + h * {_sum(terms, ind)}")
        r2 = " + ".join(f"{c}{s} * {c}{s}" for c in P)
        out.append(f"{ind}a = kc * (l0 / math.sqrt({r2}) - 1.0)")
        for i, (acc, c) in enumerate(zip(A, P, strict=True)):
            tail = " - g" if i == len(P) - 1 else ""
            out.append(f"{ind}{acc}{s} = a * {c}{s}{tail}")
    for base, src in zip(pos + vel, U + A, strict=True):
        terms = [(float(B[s]), f"{src}{s}") for s in range(NS)]
        out.append(f"{ind}{base}_new = {base} + h * {_sum(terms, ind)}")
    out.append(f"{ind}return {', '.join(f'{b}_new' for b in pos + vel)}")
    return out


def _radial_step(name: str, model: tuple, doc: list[str]) -> list[str]:
    pos, vel, P, U, _ = model
    A_, B = dop.A, dop.B
    D = [f"D{c}" for c in P + U]
    ind = "    "
    args = ", ".join(pos + vel)
    out = ["", "", "@nb.njit(cache=True)", f"def {name}({args}, t, dr, kc, l0, g):", *doc]
    for s in range(NS):
        if s == 0:
            out += [f"{ind}{', '.join(f'{c}0' for c in P + U)} = {args}"]
        else:
            for comp, base, src in zip(P + U, pos + vel, D, strict=True):
                terms = [(float(A_[s, j]), f"{src}{j}") for j in range(s)]
                out.append(f"{ind}{comp}{s} = {base} + dr * {_sum(terms, ind)}")
        r2 = " + ".join(f"{c}{s} * {c}{s}" for c in P)
        rdot = " + ".join(f"{c}{s} * {u}{s}" for c, u in zip(P, U, strict=True))
        out += [f"{ind}r = math.sqrt({r2})", f"{ind}DT{s} = r / ({rdot})",
                f"{ind}a = kc * (l0 / r - 1.0)"]
        for c, u in zip(P, U, strict=True):
            out.append(f"{ind}D{c}{s} = {u}{s} * DT{s}")
        for i, c in enumerate(P):
            if i == len(P) - 1:
                out.append(f"{ind}D{U[i]}{s} = (a * {c}{s} - g) * DT{s}")
            else:
                out.append(f"{ind}D{U[i]}{s} = a * {c}{s} * DT{s}")
    for base, src in zip([*pos, *vel, "t"], [*D, "DT"], strict=True):
        terms = [(float(B[s]), f"{src}{s}") for s in range(NS)]
        out.append(f"{ind}{base}_new = {base} + dr * {_sum(terms, ind)}")
    out.append(f"{ind}return {', '.join(f'{b}_new' for b in [*pos, *vel, 't'])}")
    return out


def generate() -> str:
    """The source text of ``slip_gym/slip/_dop853.py``."""
    out = [
        '"""DOP853 stance step, unrolled (generated by tools/generate_dop853_kernel.py; do not',
        'edit by hand)."""',
        "",
        "import math",
        "",
        "import numba as nb",
    ]
    out += _stance_step("dop853_stance_step", _PLANAR, [
        '    """One DOP853 step of size h [s] of p\'\' = kc (l0 / |p| - 1) p - g e_y.',
        "",
        "    kc = k / m [1/s^2]; returns the new (x, y, vx, vy).",
        '    """',
    ])
    out += _radial_step("dop853_radial_step", _PLANAR, [
        '    """One DOP853 step of size dr [m] with the leg length r = |p| as the independent',
        "    variable (Henon's trick): dz/dr = (dz/dt) / r' for z = (x, y, vx, vy, t), so a",
        "    step of dr = l0 - |p| lands on the lift-off event r = l0.",
        "",
        "    Returns the new (x, y, vx, vy, t).",
        '    """',
    ])
    out += _stance_step("dop853_stance_step_3d", _SPATIAL, [
        '    """One DOP853 step of size h [s] of p\'\' = kc (l0 / |p| - 1) p - g e_z in space',
        "    (x forward, y to the left, z up).",
        "",
        "    kc = k / m [1/s^2]; returns the new (x, y, z, vx, vy, vz).",
        '    """',
    ])
    out += _radial_step("dop853_radial_step_3d", _SPATIAL, [
        '    """The spatial form of :func:`dop853_radial_step`: one DOP853 step of size dr [m]',
        "    in the leg length r = |p|, for the state (x, y, z, vx, vy, vz, t).",
        "",
        "    Returns the new (x, y, z, vx, vy, vz, t).",
        '    """',
    ])
    return "\n".join(out) + "\n"


def main() -> None:
    OUT.write_text(generate())
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
