"""PSD sampling, basis conversion and truncation against closed forms."""
import math

import numpy as np
import pytest
from scipy import stats

from chips import psd as P


def test_sampling_reproducible_and_in_range():
    p = P.LogNormalPSD()
    a = P.sample_diameters(p, 1000, np.random.default_rng(7))
    b = P.sample_diameters(p, 1000, np.random.default_rng(7))
    c = P.sample_diameters(p, 1000, np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= p.d_min and a.max() <= p.d_max


@pytest.mark.parametrize("psd", [P.LogNormalPSD(), P.default_psd(),
                                 P.TabulatedPSD(sizes=(0.05e-3, 0.2e-3, 0.5e-3, 2e-3),
                                                passing=(0.0, 0.3, 0.7, 1.0), basis="number")])
def test_samples_follow_number_cdf(psd):
    """KS test of 20000 samples against the truncated number CDF (fixed seed; p > 1e-3)."""
    d = P.sample_diameters(psd, 20000, np.random.default_rng(1))
    res = stats.kstest(d, lambda x: P.cdf(psd, x, "number"))
    assert res.pvalue > 1e-3


def test_lognormal_truncation_loss_against_monte_carlo():
    """Dropped number/mass fractions against an untruncated numpy log-normal sample."""
    p = P.LogNormalPSD(median=0.3e-3, sigma_ln=0.8, basis="number")
    loss = P.truncation_loss(p)
    rng = np.random.default_rng(3)
    n = 400_000
    d = rng.lognormal(math.log(p.median), p.sigma_ln, n)
    out = (d < p.d_min) | (d > p.d_max)
    f_num = out.mean()
    se_num = math.sqrt(f_num * (1 - f_num) / n)
    assert abs(loss["number_dropped"] - f_num) < 5 * se_num
    m = d ** 3
    f_mass = m[out].sum() / m.sum()
    # mass fraction of a heavy-tailed sample: bootstrap-free error bar from the ratio estimator
    w = m / m.mean()
    se_mass = np.std(w * (out - f_mass)) / math.sqrt(n)
    assert abs(loss["mass_dropped"] - f_mass) < 5 * se_mass


def test_hatch_choate_table_conversion():
    """A mass table built from a log-normal by mass has the Hatch-Choate number median."""
    mu3, s = math.log(0.5e-3), 0.5
    sizes = np.geomspace(0.02e-3, 10e-3, 600)
    q3 = stats.norm.cdf((np.log(sizes) - mu3) / s)
    q3 = (q3 - q3[0]) / (q3[-1] - q3[0])
    t = P.TabulatedPSD(sizes=tuple(sizes), passing=tuple(q3), basis="mass",
                       d_min=sizes[0], d_max=sizes[-1])
    d0_expected = math.exp(mu3 - 3 * s * s)
    q0 = t.untruncated_cdf(d0_expected, "number")
    assert abs(q0 - 0.5) < 2e-3
    # and the round trip: the mass CDF at the mass median is 1/2
    assert abs(t.untruncated_cdf(0.5e-3, "mass") - 0.5) < 1e-3


def test_lognormal_basis_conversion_against_sample():
    """The number-sampled diameters carry the mass distribution: mass median = d3."""
    p = P.LogNormalPSD(median=0.4e-3, sigma_ln=0.3, basis="mass", d_min=0.01e-3, d_max=50e-3)
    d = np.sort(P.sample_diameters(p, 200_000, np.random.default_rng(5)))
    m = np.cumsum(d ** 3)
    d50_mass = d[np.searchsorted(m, 0.5 * m[-1])]
    assert abs(d50_mass / 0.4e-3 - 1.0) < 0.01


def test_sample_to_mass():
    p = P.default_psd()
    d = P.sample_to_mass(p, 1e-5, 2900.0, np.random.default_rng(2))
    m = 2900.0 * P.sphere_volume(d)
    assert m.sum() >= 1e-5 and m[:-1].sum() < 1e-5
    # mean volume against the sample mean (law of large numbers, 5 sigma)
    d = P.sample_diameters(p, 100_000, np.random.default_rng(4))
    v = P.sphere_volume(d)
    assert abs(v.mean() - P.mean_volume(p)) < 5 * v.std() / math.sqrt(v.size)


def test_log_uniform_mass_closed_form():
    """Log-uniform by mass on [a, b]: number CDF (a^-3 - d^-3)/(a^-3 - b^-3)."""
    p = P.default_psd()
    a, b = 0.1e-3, 1e-3
    d = np.geomspace(a, b, 7)
    expect = (a ** -3 - d ** -3) / (a ** -3 - b ** -3)
    assert np.allclose(P.cdf(p, d, "number"), expect, rtol=1e-12, atol=1e-14)
    assert P.truncation_loss(p)["mass_dropped"] == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("kw, key", [({"d_min": 0.0}, "d_min"), ({"d_max": 0.05e-3}, "d_max"),
                                     ({"basis": "volume"}, "basis"),
                                     ({"sigma_ln": -1.0}, "sigma_ln")])
def test_bad_input(kw, key):
    with pytest.raises(ValueError, match=key):
        P.LogNormalPSD(**kw)


def test_bad_table():
    with pytest.raises(ValueError, match="passing"):
        P.TabulatedPSD(sizes=(1e-4, 1e-3), passing=(0.0, 0.9))
    with pytest.raises(ValueError, match="d_min"):
        P.TabulatedPSD(d_min=0.05e-3)


@pytest.mark.parametrize("section", ["transport", "repose"])
def test_config_section_lognormal_uses_its_median_and_width(section):
    # the transport and repose sections carry one chip size field set; the log-normal option
    # of either uses the section's own median and sigma_ln (repose once ignored them)
    import chips
    cls = {"transport": chips.params.Transport, "repose": chips.params.Repose}[section]
    sec = cls(psd="lognormal_mass", median=0.5e-3, sigma_ln=0.3, d_min=0.1e-3, d_max=1.9e-3)
    psd = P.from_section(sec)
    assert (psd.median, psd.sigma_ln, psd.basis) == (0.5e-3, 0.3, "mass")
    # by number the median is d3 exp(-3 s^2) (Hatch-Choate); 4000 draws: the sample median of
    # ln d has a standard error ~1.25 s / sqrt(n) = 0.006, the bound is 5 of those
    d = P.chip_diameters(sec, 4000, np.random.default_rng(3))
    assert abs(np.median(np.log(d)) - (math.log(0.5e-3) - 3 * 0.3 ** 2)) < 0.03
    mono = cls(psd="mono", d_min=0.4e-3, d_max=0.6e-3)
    assert P.from_section(mono) is None
    assert np.all(P.chip_diameters(mono, 5, np.random.default_rng(0)) == 0.6e-3)
    assert P.chip_mean_volume(mono) == P.sphere_volume(0.6e-3)
