"""The independent reference vectors (data/reference/vectors.json) through the
package, on the f64 reference engine, to relative 1e-9 (as tests/reference_vectors.rs)."""

import numpy as np
import pytest

import hsm_gpu as hsm

REL = 1e-9


def design(v):
    return hsm.Design(
        r_a=v["R_A"], lambda_max=v["lmax"], h=v["H"], beta=v["beta"], psi=v["psi"], l=v["l"], r_b=v["R_B"], alpha=v["alpha"]
    )


def test_eaf_and_lambda(vectors):
    checked = 0
    for case in vectors["cases"]:
        d = design(case["design"])
        poses = np.array([p["position"] + p["angles_deg"] for p in case["poses"]], dtype=np.float64)
        r = hsm.eaf(d, poses, backend="reference")
        for i, p in enumerate(case["poses"]):
            assert bool(r["reachable"][i]) == p["reachable"]
            if p["reachable"]:
                np.testing.assert_allclose(r["lambda"][i], p["lambda"], rtol=REL)
                assert r["eaf"][i] == pytest.approx(p["eaf"], rel=REL)
                checked += 1
    assert checked >= 6


def test_geaf_z_limits_and_analytic_three_sigma(vectors):
    for case in vectors["cases"]:
        d = design(case["design"])
        g = hsm.geaf(d, backend="reference")
        assert g["z_limits"] == pytest.approx(case["z_limits"], rel=REL)
        # A case without a GEAF gives none to compare (as tests/reference_vectors.rs).
        if case["geaf"] is not None:
            assert g["geaf"] == pytest.approx(case["geaf"], rel=REL)
        if "mc_3sigma_analytic_um_deg" in case:
            mc = hsm.montecarlo(d, trials=2, backend="reference")
            assert mc["three_sigma_analytic"] == pytest.approx(case["mc_3sigma_analytic_um_deg"], rel=REL)
