"""Write ``stigmergy/ziggurat.py``: numpy's tables of its normal ziggurat, as literals.

numpy draws ``standard_normal`` with a 256-layer ziggurat on 64-bit outputs whose
tables live in its C sources (``numpy/random/src/distributions/ziggurat_constants.h``),
not in its Python API. numba ships the same numbers (``numba.np.random._constants``,
a private module); this script copies them once into a module of the project, so that
nothing imports a private module at run time::

    python tools/ziggurat_tables.py

``tests/stigmergy/test_draws.py`` holds the tables to numpy: millions of compiled draws
equal ``Generator.standard_normal``'s, value for value, which would fail for a wrong
entry of any layer that the draws reach.
"""

from __future__ import annotations

from pathlib import Path

from numba.np.random import _constants as numpy_tables

TARGET = Path(__file__).resolve().parents[1] / "stigmergy" / "ziggurat.py"
HEADER = '''"""numpy's tables of the 256-layer normal ziggurat (64-bit); generated, do not edit.

Written by ``tools/ziggurat_tables.py`` from numpy's ``ziggurat_constants.h``;
``tests/stigmergy/test_draws.py`` holds the draws of :mod:`stigmergy.draws` that use
them equal to numpy's ``standard_normal``.
"""

import numpy as np

'''


def _rows(name: str, values: list, per_line: int, dtype: str) -> str:
    lines = [f"{name} = np.array(["]
    for start in range(0, len(values), per_line):
        lines.append("    " + " ".join(f"{v}," for v in values[start : start + per_line]))
    lines.append(f"], dtype=np.{dtype})  # fmt: skip")
    return "\n".join(lines)


def main() -> None:
    ki = [hex(int(v)) for v in numpy_tables.ki_double]
    wi = [repr(float(v)) for v in numpy_tables.wi_double]
    fi = [repr(float(v)) for v in numpy_tables.fi_double]
    text = HEADER + "\n\n".join(
        [
            "#: Layer bounds of the 52-bit magnitude: accept without the density test below.\n"
            + _rows("KI", ki, 4, "uint64"),
            "#: Layer widths: a magnitude times WI[layer] is the candidate value.\n"
            + _rows("WI", wi, 3, "float64"),
            "#: The density exp(-x²/2) at each layer's edge.\n" + _rows("FI", fi, 3, "float64"),
            f"#: Start of the tail beyond the base layer, and its inverse.\n"
            f"R = {float(numpy_tables.ziggurat_nor_r)!r}\n"
            f"INV_R = {float(numpy_tables.ziggurat_nor_inv_r)!r}\n",
        ]
    )
    TARGET.write_text(text)
    print(f"wrote {TARGET}")


if __name__ == "__main__":
    main()
