"""Compare the built-in FElupe tyre with CalculiX on the same mesh (issue 11 item 4).

Writes the exported deck (default 0.8/4 deg mesh, inflated to 200 kPa with NLGEOM, 30 modes
from a perturbation ``*FREQUENCY`` step), runs ``ccx`` and prints the first 30 frequencies
against the shipped ``builtin:fe3d-unloaded`` model's. Takes 2-5 minutes on one core.

    python examples/calculix/compare_fe3d.py WORKDIR [C3D8I|C3D8] [BULK_RATIO]
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import decks  # noqa: E402

from contactsim import resolve_model  # noqa: E402
from contactsim.importers import read_dat_eigenvalues  # noqa: E402


def main() -> None:
    work = Path(sys.argv[1] if len(sys.argv) > 1 else "fe3d_ccx")
    element = sys.argv[2] if len(sys.argv) > 2 else "C3D8I"
    bulk = float(sys.argv[3]) if len(sys.argv) > 3 else None
    out = decks.fe3d_deck(work, "fe3d", n_modes=30, element=element, bulk_ratio=bulk)
    subprocess.run(["ccx", "-i", "fe3d"], cwd=work, check=True, capture_output=True)
    f_ccx = read_dat_eigenvalues(work / "fe3d.dat")["frequency"]
    f_fe = resolve_model("builtin:fe3d-unloaded").omega[:30] / (2 * np.pi)
    print(f"{out['n_nodes']} nodes, {element}, bulk ratio {bulk or 'as FElupe (500)'}")
    print(" mode  FElupe Hz  CalculiX Hz  difference")
    for k, (a, b) in enumerate(zip(f_fe, f_ccx, strict=False)):
        print(f" {k + 1:4d} {a:10.2f} {b:12.2f}  {100 * (b / a - 1):+7.1f} %")


if __name__ == "__main__":
    main()
