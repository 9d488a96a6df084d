//! Every value of the independent reference vectors (data/reference/vectors.json, the
//! specification's values, computed independently of this code) reproduced by the f64 reference
//! path to relative 1e-9.

use hsm_model::accuracy::{eaf_determinant, eaf_svd, geaf, EafMethod};
use hsm_model::design::{Design, Problem};
use hsm_model::error_model::error_matrix;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse, Pose};
use hsm_model::montecarlo::{analytic_three_sigma, max_over_poses, region_error_matrices};
use hsm_model::region::Region;
use serde_json::Value;

const REL: f64 = 1e-9;

fn vectors() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference/vectors.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn design(v: &Value) -> Design {
    Design::from_degrees(
        f(&v["R_A"]),
        f(&v["lmax"]),
        f(&v["H"]),
        f(&v["beta"]),
        f(&v["psi"]),
        f(&v["l"]),
        f(&v["R_B"]),
        f(&v["alpha"]),
    )
}

fn pose(v: &Value) -> Pose {
    let p: Vec<f64> = v["position"].as_array().unwrap().iter().map(f).collect();
    let a: Vec<f64> = v["angles_deg"].as_array().unwrap().iter().map(f).collect();
    Pose::from_degrees(p[0], p[1], p[2], a[0], a[1], a[2])
}

/// Relative closeness with an absolute floor `scale * REL` for entries near zero.
fn check(what: &str, got: f64, want: f64, scale: f64) {
    let err = (got - want).abs();
    assert!(
        err <= REL * want.abs().max(scale),
        "{what}: got {got:e}, want {want:e}, error {err:e} (relative {:e})",
        err / want.abs().max(1e-300)
    );
}

#[test]
fn lambda_eaf_and_error_matrix() {
    let v = vectors();
    let mut checked = 0;
    for (ci, case) in v["cases"].as_array().unwrap().iter().enumerate() {
        let g = Geometry::from_design(&design(&case["design"]));
        for (pi, pv) in case["poses"].as_array().unwrap().iter().enumerate() {
            let p = pose(pv);
            let sol = inverse(&g, &p);
            assert_eq!(
                sol.is_ok(),
                pv["reachable"].as_bool().unwrap(),
                "case {ci} pose {pi}"
            );
            let Ok(sol) = sol else { continue };
            for (i, want) in pv["lambda"].as_array().unwrap().iter().enumerate() {
                check(
                    &format!("case {ci} pose {pi} lambda_{i}"),
                    sol.lambda[i],
                    f(want),
                    1.0,
                );
            }
            let want_eaf = f(&pv["eaf"]);
            check(
                &format!("case {ci} pose {pi} EAF (SVD)"),
                eaf_svd(&g, &p).eaf,
                want_eaf,
                0.0,
            );
            check(
                &format!("case {ci} pose {pi} EAF (determinant)"),
                eaf_determinant(&g, &p).eaf,
                want_eaf,
                0.0,
            );
            if let Some(rows) = pv["E"].as_array() {
                let e = error_matrix(&sol, &p.position, &p.rotation())
                    .unwrap_or_else(|| panic!("case {ci} pose {pi}: E is singular"));
                let scale = e.amax();
                for (r, row) in rows.iter().enumerate() {
                    for (c, want) in row.as_array().unwrap().iter().enumerate() {
                        check(
                            &format!("case {ci} pose {pi} E[{r}][{c}]"),
                            e[(r, c)],
                            f(want),
                            scale,
                        );
                    }
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
}

#[test]
fn z_limits_geaf_and_analytic_three_sigma() {
    let v = vectors();
    for (ci, case) in v["cases"].as_array().unwrap().iter().enumerate() {
        let d = design(&case["design"]);
        let g = Geometry::from_design(&d);
        let (z0, z1) = g.z_limits().unwrap();
        let want = case["z_limits"].as_array().unwrap();
        check(&format!("case {ci} z_min"), z0, f(&want[0]), 1.0);
        check(&format!("case {ci} z_max"), z1, f(&want[1]), 1.0);
        let region = Region::new(&g, &Problem::new(d).region).unwrap();
        if let Some(want) = case["geaf"].as_f64() {
            check(
                &format!("case {ci} GEAF (SVD)"),
                geaf(&g, &region, EafMethod::Svd).geaf,
                want,
                0.0,
            );
            check(
                &format!("case {ci} GEAF (determinant)"),
                geaf(&g, &region, EafMethod::Determinant).geaf,
                want,
                0.0,
            );
        }
        if let Some(want) = case["mc_3sigma_analytic_um_deg"].as_array() {
            let p = Problem::new(d);
            let es = region_error_matrices(&p).unwrap();
            let got = max_over_poses(es.iter().map(|e| analytic_three_sigma(e, &p.budget)));
            for j in 0..6 {
                check(
                    &format!("case {ci} analytic 3 sigma [{j}]"),
                    got[j],
                    f(&want[j]),
                    0.0,
                );
            }
        }
    }
}
