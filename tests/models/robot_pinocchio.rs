//! Cross-check of kinematics and dynamics against Pinocchio.
//!
//! `fixtures/pinocchio_nadia.json` was written by `scripts/pin_fixture.py` (Pinocchio 3.9.0)
//! on `robots/nadia/nadia.urdf`; this test reads only the fixture and the URDF. Every quantity
//! must agree within `TOLERANCE` (absolute, SI units) after matching joints by name, since the
//! two libraries may order the generalized coordinates differently.
//!
//! Other robots: `TELEASSIST_PIN_PAIRS="a.urdf=a.json;b.urdf=b.json"` makes
//! `env_selected_urdfs_agree_with_pinocchio` run the same comparison on each pair
//! (`scripts/check_external_urdfs.sh` does this for two public humanoids). Those are loaded
//! with `LoadOptions::allow_massless_bodies` (romeo's finger links have zero mass, which
//! Pinocchio accepts); nadia.urdf is loaded strictly, as the plant needs it.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{DVector, Matrix6xX};
use serde::Deserialize;
use teleassist::robot::{
    Data, FrameKind, LoadOptions, Model, ReferenceFrame, ccrba_with_drift,
    center_of_mass_with_velocity, compute_generalized_gravity, compute_joint_jacobians, crba,
    frame_jacobian, jacobian_center_of_mass, nadia_urdf_path, nonlinear_effects, rnea,
};

use crate::support::root;

/// Absolute agreement required for every entry, in SI units.
const TOLERANCE: f64 = 1e-9;

#[derive(Debug, Deserialize)]
struct Fixture {
    pinocchio_version: String,
    urdf: String,
    nq: usize,
    nv: usize,
    gravity: Vec<f64>,
    total_mass: f64,
    joints: Vec<FixtureJoint>,
    frame_names: Vec<String>,
    cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
struct FixtureJoint {
    name: String,
    idx_q: usize,
    idx_v: usize,
    nq: usize,
    nv: usize,
}

#[derive(Debug, Deserialize)]
struct Case {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    nle: Vec<f64>,
    tau: Vec<f64>,
    gravity_torque: Vec<f64>,
    com: Vec<f64>,
    vcom: Vec<f64>,
    com_jacobian: Vec<Vec<f64>>,
    centroidal_matrix: Vec<Vec<f64>>,
    centroidal_momentum: Vec<f64>,
    centroidal_drift: Vec<f64>,
    frames: BTreeMap<String, FrameReference>,
}

#[derive(Debug, Deserialize)]
struct FrameReference {
    translation: Vec<f64>,
    rotation: Vec<Vec<f64>>,
    jacobian_local: Vec<Vec<f64>>,
    jacobian_world: Vec<Vec<f64>>,
    jacobian_local_world_aligned: Vec<Vec<f64>>,
}

/// How our generalized coordinates map onto Pinocchio's.
struct CoordinateMap {
    /// `v_index[i]`: Pinocchio's index of our velocity coordinate i.
    v_index: Vec<usize>,
    /// Per joint of ours: Pinocchio's first q index and its q size (2 for a continuous joint
    /// stored as (cos, sin); ours stores the angle).
    q_source: Vec<(usize, usize)>,
}

impl CoordinateMap {
    fn new(model: &Model, fixture: &Fixture) -> Result<CoordinateMap, String> {
        if model.nv() != fixture.nv {
            return Err(format!("nv: ours {}, Pinocchio {}", model.nv(), fixture.nv));
        }
        let by_name: BTreeMap<&str, &FixtureJoint> = fixture
            .joints
            .iter()
            .map(|j| (j.name.as_str(), j))
            .collect();
        let mut v_index: Vec<usize> = (0..6).collect();
        let mut q_source = Vec::new();
        for name in model.joint_names() {
            let joint = by_name
                .get(name.as_str())
                .ok_or_else(|| format!("joint `{name}` is not in the Pinocchio model"))?;
            if joint.nv != 1 || !(joint.nq == 1 || joint.nq == 2) {
                return Err(format!("joint `{name}`: nq {} nv {}", joint.nq, joint.nv));
            }
            v_index.push(joint.idx_v);
            q_source.push((joint.idx_q, joint.nq));
        }
        if model.joint_names().len() != fixture.joints.len() {
            return Err(format!(
                "joints: ours {}, Pinocchio {}",
                model.joint_names().len(),
                fixture.joints.len()
            ));
        }
        Ok(CoordinateMap { v_index, q_source })
    }

    fn configuration(&self, pin_q: &[f64]) -> DVector<f64> {
        let mut q = Vec::with_capacity(7 + self.q_source.len());
        q.extend_from_slice(&pin_q[..7]);
        for &(idx, nq) in &self.q_source {
            q.push(if nq == 1 {
                pin_q[idx]
            } else {
                pin_q[idx + 1].atan2(pin_q[idx])
            });
        }
        DVector::from_vec(q)
    }

    fn tangent(&self, pin_v: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.v_index.len(), self.v_index.iter().map(|&i| pin_v[i]))
    }
}

/// Largest absolute error of each quantity over all cases, with where it happened.
#[derive(Default)]
struct Errors {
    worst: BTreeMap<String, (f64, String)>,
}

impl Errors {
    fn record(&mut self, quantity: &str, error: f64, location: String) {
        let entry = self
            .worst
            .entry(quantity.to_string())
            .or_insert((0.0, String::new()));
        // a NaN must count as the worst error
        if error.is_nan() || error > entry.0 {
            *entry = (error, location);
        }
    }

    fn vector(&mut self, quantity: &str, case: usize, ours: &[f64], reference: &[f64]) {
        assert_eq!(ours.len(), reference.len(), "{quantity}: length");
        for (i, (o, r)) in ours.iter().zip(reference).enumerate() {
            self.record(quantity, (o - r).abs(), format!("case {case}, entry {i}"));
        }
    }

    /// `ours` (rows × our columns) against `reference` rows with Pinocchio's column order.
    fn columns(
        &mut self,
        quantity: &str,
        case: usize,
        ours: impl Fn(usize, usize) -> f64,
        reference: &[Vec<f64>],
        map: &CoordinateMap,
    ) {
        for (r, row) in reference.iter().enumerate() {
            for (c, &pin_c) in map.v_index.iter().enumerate() {
                let error = (ours(r, c) - row[pin_c]).abs();
                self.record(quantity, error, format!("case {case}, row {r}, column {c}"));
            }
        }
    }

    fn report(&self, label: &str) -> Result<String, String> {
        let mut table = format!("{label}: max |ours − Pinocchio| per quantity\n");
        let mut failed = Vec::new();
        for (quantity, (error, location)) in &self.worst {
            let _ = writeln!(table, "  {quantity:<34} {error:9.3e}  ({location})");
            if error.is_nan() || *error > TOLERANCE {
                failed.push(quantity.clone());
            }
        }
        if failed.is_empty() {
            Ok(table)
        } else {
            Err(format!("{table}above {TOLERANCE:e}: {}", failed.join(", ")))
        }
    }
}

fn load_fixture(path: &Path) -> Fixture {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read fixture {}: {e}", path.display()));
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("fixture {} is malformed: {e}", path.display()))
}

/// Runs every case of `fixture` through our algorithms; returns the error table or a failure.
fn compare(urdf: &Path, fixture_path: &Path, options: &LoadOptions) -> Result<String, String> {
    let fixture = load_fixture(fixture_path);
    let model = Model::from_urdf_file_with(urdf, options)
        .map_err(|e| format!("{}: our loader rejects it: {e}", urdf.display()))?;
    let map = CoordinateMap::new(&model, &fixture)?;
    if fixture.gravity != [0.0, 0.0, -9.81] {
        return Err(format!("fixture gravity {:?}", fixture.gravity));
    }
    if model.nq() != 7 + model.joint_names().len() {
        return Err(format!(
            "nq {} for {} joints",
            model.nq(),
            model.joint_names().len()
        ));
    }
    let _ = fixture.nq; // Pinocchio's nq differs from ours for continuous joints only

    let frames: Vec<(String, usize)> = fixture
        .frame_names
        .iter()
        .map(|name| {
            model
                .frame_index_of_kind(name, FrameKind::Link)
                .map(|f| (name.clone(), f))
                .ok_or_else(|| format!("frame `{name}` not in our model"))
        })
        .collect::<Result<_, _>>()?;

    let mut errors = Errors::default();
    errors.record(
        "total mass",
        (model.total_mass() - fixture.total_mass).abs(),
        "model".to_string(),
    );
    let mut data = Data::new(&model);
    let mut jacobian = Matrix6xX::zeros(model.nv());
    for (k, case) in fixture.cases.iter().enumerate() {
        let q = map.configuration(&case.q);
        let v = map.tangent(&case.v);
        let a = map.tangent(&case.a);
        let permute = |x: &[f64]| map.tangent(x);

        crba(&model, &mut data, &q);
        errors.columns(
            "mass matrix M",
            k,
            |r, c| data.m[(r, c)],
            &permuted_rows(&case.mass_matrix, &map),
            &map,
        );
        nonlinear_effects(&model, &mut data, &q, &v);
        errors.vector(
            "non-linear effects h",
            k,
            data.nle.as_slice(),
            permute(&case.nle).as_slice(),
        );
        rnea(&model, &mut data, &q, &v, &a);
        errors.vector(
            "RNEA tau",
            k,
            data.tau.as_slice(),
            permute(&case.tau).as_slice(),
        );
        compute_generalized_gravity(&model, &mut data, &q);
        errors.vector(
            "generalized gravity g",
            k,
            data.g.as_slice(),
            permute(&case.gravity_torque).as_slice(),
        );

        center_of_mass_with_velocity(&model, &mut data, &q, &v);
        errors.vector("CoM", k, data.com.as_slice(), &case.com);
        errors.vector("CoM velocity", k, data.vcom.as_slice(), &case.vcom);
        jacobian_center_of_mass(&model, &mut data, &q);
        errors.columns(
            "CoM Jacobian",
            k,
            |r, c| data.jcom[(r, c)],
            &case.com_jacobian,
            &map,
        );

        ccrba_with_drift(&model, &mut data, &q, &v);
        errors.columns(
            "A_G",
            k,
            |r, c| data.ag[(r, c)],
            &case.centroidal_matrix,
            &map,
        );
        errors.vector(
            "h_G = A_G v",
            k,
            data.hg.as_slice(),
            &case.centroidal_momentum,
        );
        errors.vector(
            "drift dA_G v",
            k,
            data.dag_v.as_slice(),
            &case.centroidal_drift,
        );

        compute_joint_jacobians(&model, &mut data, &q);
        for (name, frame) in &frames {
            let reference = case
                .frames
                .get(name)
                .ok_or_else(|| format!("case {k} has no frame `{name}`"))?;
            for (kind, reference_jacobian, label) in [
                (
                    ReferenceFrame::Local,
                    &reference.jacobian_local,
                    "Jacobian LOCAL",
                ),
                (
                    ReferenceFrame::World,
                    &reference.jacobian_world,
                    "Jacobian WORLD",
                ),
                (
                    ReferenceFrame::LocalWorldAligned,
                    &reference.jacobian_local_world_aligned,
                    "Jacobian LOCAL_WORLD_ALIGNED",
                ),
            ] {
                frame_jacobian(&model, &mut data, *frame, kind, &mut jacobian);
                errors.columns(label, k, |r, c| jacobian[(r, c)], reference_jacobian, &map);
            }
            // frame_jacobian has updated data.o_m_f[frame]
            let placement = &data.o_m_f[*frame];
            for (i, &expected) in reference.translation.iter().enumerate() {
                errors.record(
                    "frame translation",
                    (placement.translation[i] - expected).abs(),
                    format!("case {k}, frame {name}, entry {i}"),
                );
            }
            for (r, row) in reference.rotation.iter().enumerate() {
                for (c, &expected) in row.iter().enumerate() {
                    errors.record(
                        "frame rotation",
                        (placement.rotation[(r, c)] - expected).abs(),
                        format!("case {k}, frame {name}, entry ({r}, {c})"),
                    );
                }
            }
        }
    }
    let label = format!(
        "{} vs Pinocchio {} ({}, {} cases, {} frames)",
        urdf.display(),
        fixture.pinocchio_version,
        fixture.urdf,
        fixture.cases.len(),
        frames.len()
    );
    errors.report(&label)
}

/// Pinocchio's square matrix with its rows reordered to ours (columns left in Pinocchio's
/// order for [`Errors::columns`]).
fn permuted_rows(matrix: &[Vec<f64>], map: &CoordinateMap) -> Vec<Vec<f64>> {
    map.v_index.iter().map(|&i| matrix[i].clone()).collect()
}

#[test]
fn nadia_kinematics_and_dynamics_agree_with_pinocchio() {
    let urdf = nadia_urdf_path();
    let fixture = root().join("fixtures/pinocchio_nadia.json");
    match compare(&urdf, &fixture, &LoadOptions::default()) {
        Ok(table) => println!("{table}"),
        Err(failure) => panic!("{failure}"),
    }
}

#[test]
fn nadia_fixture_covers_the_required_quantities() {
    // The cross-check needs ≥ 20 configurations and these frames; a regenerated fixture with
    // fewer would silently weaken the check above.
    let fixture = load_fixture(&root().join("fixtures/pinocchio_nadia.json"));
    assert!(fixture.cases.len() >= 20, "{} cases", fixture.cases.len());
    for frame in [
        "LEFT_PALM",
        "RIGHT_PALM",
        "LEFT_SOLE",
        "RIGHT_SOLE",
        "CHEST",
        "HEAD_CAMERA",
    ] {
        assert!(
            fixture.frame_names.iter().any(|f| f == frame),
            "{frame} missing"
        );
    }
    assert_eq!(fixture.joints.len(), 31);
}

/// Pairs from `TELEASSIST_PIN_PAIRS` (`urdf=fixture;urdf=fixture`), paths as given.
fn env_pairs() -> Result<Vec<(PathBuf, PathBuf)>, String> {
    let Ok(spec) = std::env::var("TELEASSIST_PIN_PAIRS") else {
        return Ok(Vec::new());
    };
    spec.split(';')
        .filter(|s| !s.trim().is_empty())
        .map(|pair| {
            pair.split_once('=')
                .map(|(u, f)| (PathBuf::from(u.trim()), PathBuf::from(f.trim())))
                .ok_or_else(|| format!("TELEASSIST_PIN_PAIRS entry `{pair}` is not urdf=fixture"))
        })
        .collect()
}

#[test]
fn env_selected_urdfs_agree_with_pinocchio() {
    let pairs = env_pairs().unwrap_or_else(|e| panic!("{e}"));
    if pairs.is_empty() {
        println!(
            "TELEASSIST_PIN_PAIRS not set: no external URDF compared \
             (scripts/check_external_urdfs.sh sets it)"
        );
        return;
    }
    let third_party = LoadOptions {
        allow_massless_bodies: true,
    };
    let mut failures = Vec::new();
    for (urdf, fixture) in &pairs {
        match compare(urdf, fixture, &third_party) {
            Ok(table) => println!("{table}"),
            Err(failure) => {
                println!("{failure}");
                failures.push(failure);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
