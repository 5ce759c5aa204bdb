//! The training phase (paper §IV-A): the demonstrator records its demonstrations in simulation
//! on the ghost robot ([`ghost`]), the task models are learned from them, and
//! `teleassist train-tasks SCENARIO` caches them as files.
//!
//! What a scenario trains depends on its objects: a door gets its task library ([`door`], 20
//! reaches per task, learned exactly as the trials learn it); a punch target gets the punch
//! models ([`punch`]); a scenario with both gets both.
//!
//! Files, under `OUT/<scenario file stem>/`: `open-lever.json`, `push-leaf.json` (one
//! [`SavedModel`] per door task) and `door-demonstrations.csv`; `punch.json` (a body-part set
//! with parts `left_hand`, `left_forearm`, `chest`) and `punch-demonstrations.csv` (training
//! and test punches). Everything is computed before anything is written; each file is written
//! atomically. Same scenario and options ⇒ byte-identical files.

pub mod door;
pub mod ghost;
pub mod punch;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::files::{WriteError, push_orientation_cells, push_pose_cells, write_atomically};
use crate::promp::DataError;
use crate::promp::io::{DemoLayout, SavedModel, save_body_part_set, save_model};
use crate::robot::{Model, RobotFileError, load_robot};
use crate::scenario::{
    Door, PunchTarget, Scenario, ScenarioError, WorldObject, load_scenario, urdf_path,
};

pub use door::{
    DOOR_SAMPLE_PERIOD, DoorDemonstration, DoorLibrary, DoorTask, DoorTaskError, DoorTaskLibrary,
    DoorTraining, affordance_dir, door_gaze_point, door_kinematics, door_task_goal,
    hand_for_handle, learn_door_library, learn_door_tasks, palm_frame, standing_and_looking,
    template_for,
};
pub use ghost::{Ghost, GhostError};
pub use punch::{
    CHEST_PART, FITTED_PUNCH, LEFT_FOREARM_PART, LEFT_HAND_PART, PUNCH_SAMPLE_PERIOD,
    PunchDemonstration, PunchError, PunchFit, PunchLibrary, PunchSpec, PunchSplit, PunchTechnique,
    STRIKE_MISS_LIMIT_M, learn_punches, orientation_rows, punch_learn_options,
};

/// Where the cached models of the scenario at `scenario_path` live under `models_root`:
/// `models_root/<scenario file stem>/`.
pub fn cache_dir(scenario_path: &Path, models_root: &Path) -> Result<PathBuf, TrainingError> {
    let stem = scenario_path
        .file_stem()
        .ok_or_else(|| TrainingError::NoStem {
            path: scenario_path.to_path_buf(),
        })?;
    Ok(models_root.join(stem))
}

/// The demonstrator's profile in this repository.
pub fn demonstrator_profile_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("operators/demonstrator.toml")
}

/// Options of [`train_tasks`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOptions {
    /// The door's layout, templates and demonstration spec (as the trials use them, so the
    /// cached door models are the ones they learn).
    pub door: DoorTraining,
    pub punch: PunchSpec,
    /// The demonstrator's operator profile.
    pub demonstrator: PathBuf,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            door: DoorTraining::default(),
            punch: PunchSpec::default(),
            demonstrator: demonstrator_profile_path(),
        }
    }
}

/// What [`train_tasks`] learned and wrote.
#[derive(Debug, Clone)]
pub struct TrainingOutcome {
    /// The directory the files were written to.
    pub out_dir: PathBuf,
    /// Every file written, in writing order.
    pub files: Vec<PathBuf>,
    pub door: Option<DoorTaskLibrary>,
    pub punch: Option<PunchLibrary>,
}

/// Why training failed; nothing was written.
#[derive(Debug, thiserror::Error)]
pub enum TrainingError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("{}: nothing to train: expected a door or a punch target in objects", path.display())]
    NothingToTrain { path: PathBuf },
    #[error("{}: {source}", path.display())]
    Robot {
        path: PathBuf,
        #[source]
        source: Box<RobotFileError>,
    },
    #[error("{}: door tasks: {source}", path.display())]
    Door {
        path: PathBuf,
        #[source]
        source: Box<DoorTaskError>,
    },
    #[error("{}: punches: {source}", path.display())]
    Punch {
        path: PathBuf,
        #[source]
        source: Box<PunchError>,
    },
    #[error("{}: the file name has no stem to name the output directory", path.display())]
    NoStem { path: PathBuf },
    #[error(transparent)]
    Write(#[from] DataError),
    #[error(transparent)]
    WriteCsv(#[from] WriteError),
}

/// Trains the tasks of the scenario at `scenario_path` (module documentation) and writes them
/// under `out_root/<scenario file stem>/`.
pub fn train_tasks(
    scenario_path: &Path,
    out_root: &Path,
    options: &TrainOptions,
) -> Result<TrainingOutcome, TrainingError> {
    let path = || scenario_path.to_path_buf();
    let scenario = load_scenario(scenario_path)?;
    let out_dir = cache_dir(scenario_path, out_root)?;
    let (door, target) = (door_of(&scenario), punch_target_of(&scenario));
    if door.is_none() && target.is_none() {
        return Err(TrainingError::NothingToTrain { path: path() });
    }
    let model = scenario_robot(&scenario, scenario_path)?;
    let starts = &scenario.robot.start_poses;
    let door_library = door
        .map(|d| learn_door_library(&model, d, starts, &options.door))
        .transpose()
        .map_err(|source| TrainingError::Door {
            path: path(),
            source: Box::new(source),
        })?
        .map(|d| d.library);
    let punch_library = target
        .map(|t| learn_punches(&model, t, starts, &options.demonstrator, &options.punch))
        .transpose()
        .map_err(|source| TrainingError::Punch {
            path: path(),
            source: Box::new(source),
        })?;

    std::fs::create_dir_all(&out_dir).map_err(|source| WriteError {
        path: out_dir.clone(),
        source,
    })?;
    let mut files = Vec::new();
    if let Some(library) = &door_library {
        for linked in &library.tasks {
            let file = out_dir.join(format!("{}.json", linked.task.name));
            save_model(
                &file,
                &SavedModel {
                    demo_layout: DemoLayout::Pose,
                    model: linked.task.hand.clone(),
                },
            )?;
            files.push(file);
        }
        let file = out_dir.join("door-demonstrations.csv");
        write_atomically(&file, door_csv(library).as_bytes())?;
        files.push(file);
    }
    if let Some(library) = &punch_library {
        let file = out_dir.join("punch.json");
        save_body_part_set(&file, &library.models, DemoLayout::Pose)?;
        files.push(file);
        let file = out_dir.join("punch-demonstrations.csv");
        write_atomically(&file, punch_csv(library).as_bytes())?;
        files.push(file);
    }
    Ok(TrainingOutcome {
        out_dir,
        files,
        door: door_library,
        punch: punch_library,
    })
}

fn door_of(scenario: &Scenario) -> Option<&Door> {
    scenario.objects.iter().find_map(|o| match o {
        WorldObject::Door(d) => Some(d),
        _ => None,
    })
}

fn punch_target_of(scenario: &Scenario) -> Option<&PunchTarget> {
    scenario.objects.iter().find_map(|o| match o {
        WorldObject::PunchTarget(t) => Some(t),
        _ => None,
    })
}

fn scenario_robot(scenario: &Scenario, scenario_path: &Path) -> Result<Model, TrainingError> {
    load_robot(&urdf_path(scenario, scenario_path))
        .map(|(model, _)| model)
        .map_err(|source| TrainingError::Robot {
            path: scenario_path.to_path_buf(),
            source: Box::new(source),
        })
}

/// Records and learns the punches of the scenario at `scenario_path` with `spec`, writing
/// nothing (the demonstrator fit runs it many times).
pub fn learn_scenario_punches(
    scenario_path: &Path,
    demonstrator: &Path,
    spec: &PunchSpec,
) -> Result<PunchLibrary, TrainingError> {
    let scenario = load_scenario(scenario_path)?;
    let target = punch_target_of(&scenario).ok_or_else(|| TrainingError::NothingToTrain {
        path: scenario_path.to_path_buf(),
    })?;
    let model = scenario_robot(&scenario, scenario_path)?;
    learn_punches(
        &model,
        target,
        &scenario.robot.start_poses,
        demonstrator,
        spec,
    )
    .map_err(|source| TrainingError::Punch {
        path: scenario_path.to_path_buf(),
        source: Box::new(source),
    })
}

/// Header of `door-demonstrations.csv` ([`door_csv`]).
pub const DOOR_CSV_HEADER: &str = "task,demo,start,sample,time_s,px,py,pz,qx,qy,qz,qw";

/// Header of `punch-demonstrations.csv` ([`punch_csv`]).
pub const PUNCH_CSV_HEADER: &str = "technique,split,demo,sample,time_s,hand_px,hand_py,hand_pz,\
     hand_qx,hand_qy,hand_qz,hand_qw,forearm_qx,forearm_qy,forearm_qz,forearm_qw,chest_qx,\
     chest_qy,chest_qz,chest_qw";

/// The door demonstrations, one row per sample (Rust's shortest round-trip floats, so the
/// bytes are deterministic); palm in the door frame.
pub fn door_csv(library: &DoorTaskLibrary) -> String {
    let mut s = format!("{DOOR_CSV_HEADER}\n");
    let mut counts = BTreeMap::new();
    for d in &library.demonstrations {
        let k = counts.entry(d.task).or_insert(0usize);
        for (i, pose) in d.palm_in_door.iter().enumerate() {
            let _ = write!(
                s,
                "{},{},{},{},{}",
                d.task.name(),
                k,
                d.start.name,
                i,
                i as f64 * DOOR_SAMPLE_PERIOD
            );
            push_pose_cells(&mut s, pose);
            s.push('\n');
        }
        *k += 1;
    }
    s
}

/// The punches, one row per sample; everything in the target frame.
pub fn punch_csv(library: &PunchLibrary) -> String {
    let mut s = format!("{PUNCH_CSV_HEADER}\n");
    for d in &library.demonstrations {
        for i in 0..d.left_palm.len() {
            let _ = write!(
                s,
                "{},{},{},{},{}",
                d.technique.name(),
                d.split.name(),
                d.index,
                i,
                i as f64 * PUNCH_SAMPLE_PERIOD
            );
            push_pose_cells(&mut s, &d.left_palm[i]);
            push_orientation_cells(&mut s, &d.left_forearm[i]);
            push_orientation_cells(&mut s, &d.chest[i]);
            s.push('\n');
        }
    }
    s
}
