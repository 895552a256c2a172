"""The CSV table writer and the figures' line thinning: the CSV text equals the per-cell
formatting (format(float(x), fmt), str(x)) byte for byte; the thinned line keeps every run's
minimum and maximum and both ends."""

from __future__ import annotations

import numpy as np
import pytest

from sixplusthree import io
from sixplusthree.figures import envelope


def _per_cell(columns, fmt=".10g") -> bytes:
    names = list(columns)
    rows = zip(*[[format(float(x), fmt) for x in np.asarray(c)] if np.asarray(c).dtype.kind == "f"
                 else [str(x) for x in np.asarray(c)] for c in columns.values()])
    return ("\n".join([",".join(names)] + [",".join(r) for r in rows]) + "\n").encode()


@pytest.mark.parametrize("fmt", [".10g", ".6g", ".17g"])
def test_csv_table_equals_per_cell_formatting(fmt):
    rng = np.random.default_rng(0)
    n = 600
    cols = {"t": np.arange(n) * 5e-4, "wide": rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, n),
            "zeros": np.array([0.0, -0.0] * (n // 2)), "ints": rng.integers(-5, 5, n), "flags": rng.random(n) > 0.5,
            "names": np.array(["x", "y y"] * (n // 2)), "single": rng.normal(size=n).astype(np.float32),
            "edge": np.array([1e16, 123456789012.5, 5e-324] * (n // 3))}
    assert io.csv_table(cols, fmt) == _per_cell(cols, fmt)
    assert io.csv_table({"a": np.zeros(0)}) == b"a\n"
    with pytest.raises(ValueError, match="non-finite"):
        io.csv_table({"a": np.array([1.0, np.nan])})


def test_envelope_keeps_the_extremes_of_every_run():
    rng = np.random.default_rng(1)
    n, buckets = 18_001, 1500
    t = np.arange(n) * 5e-4
    y = np.cumsum(rng.normal(size=n))
    y[7777] = 1e3  # a one-sample spike
    tt, yy = envelope(t, y, buckets)
    assert len(tt) <= 2 * buckets + 4 and np.all(np.diff(tt) > 0)
    assert tt[0] == t[0] and tt[-1] == t[-1] and yy.max() == 1e3
    m = n // buckets
    for k in range(buckets):  # each run's min and max are drawn at their own times
        run = slice(k * m, (k + 1) * m)
        for i in (np.argmin(y[run]), np.argmax(y[run])):
            j = np.searchsorted(tt, t[run][i])
            assert tt[j] == t[run][i] and yy[j] == y[run][i]
    short_t, short_y = envelope(t[:3000], y[:3000], buckets)
    assert short_t is not None and len(short_t) == 3000
