"""impact.Result npz round trip (rpud.npz convention): every field comes back equal, same type."""
import dataclasses as dc

import numpy as np

import impact


def test_npz_round_trip_keeps_every_field(prescribed, tmp_path):
    r = impact.solve(dc.replace(prescribed, t_end=0.02, settle=0.01))
    assert r.event_t_s.size > 0                 # arrays with content, not only empty ones
    r = dc.replace(r, warnings=r.warnings + ("a warning", "another"))
    r2 = impact.Result.from_npz(r.to_npz(tmp_path / "impact.npz"))
    assert r2.warnings == r.warnings
    for f in dc.fields(r):
        a, b = getattr(r, f.name), getattr(r2, f.name)
        assert type(a) is type(b) and np.asarray(a).dtype == np.asarray(b).dtype, f.name
        np.testing.assert_array_equal(a, b, err_msg=f.name)
