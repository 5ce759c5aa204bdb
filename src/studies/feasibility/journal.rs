//! The journal of a running study: what makes a stopped study resumable. Before the first trial
//! runs, `OUT/trials.partial.csv` (a shard's `trials-shard-K-of-N.partial.csv`) is written with
//! the plan, as the trials CSV begins; each trial's row is appended as it finishes, in whatever
//! order the threads finish them, one `write` and an `fsync` a row. A study killed at any moment
//! leaves a journal that loses at most the trials in flight and the row being written (a last
//! line without its newline, dropped when read back). A study started where a journal of the
//! same plan and shard lies resumes it: the rows are checked against the plan as a shard's are,
//! those trials are not run again, and since a row is all the results keep of a trial, the
//! resumed study writes the bytes an uninterrupted one does. The journal is removed once the
//! results are written.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use super::plan::{Shard, StudyPlan, TrialRecord};
use super::shards::{
    ShardError, parse_trials_head, parse_trials_row, plan_differences, trials_csv_header,
    trials_csv_row,
};
use crate::files::{available_bytes, write_atomically};

/// Most bytes of a trials-CSV row besides its population and start names: the operator, the
/// method, a 20-digit seed, a time, the counts, the flags, the opening's shortest round-trip
/// float and the fault add up to under 190 (the longest row of the 600-trial cross-check is
/// 183 bytes with 6-letter names).
const ROW_BYTES_BESIDES_NAMES: u64 = 256;

/// Bytes of a study's tables and figures beyond its trials (`table.md`, `summary.json`, the PNG
/// and SVG figure: 130 kB for the 600-trial cross-check), with room to spare.
const REPORT_BYTES: u64 = 4 << 20;

/// An upper bound on what a run of `plan`'s `shard` writes in its output directory: the
/// journal, then the trials CSV (or the shard file) with the same rows, and the report.
pub fn output_bytes_bound(plan: &StudyPlan, shard: Shard) -> u64 {
    let longest = |names: &[String]| names.iter().map(String::len).max().unwrap_or(0) as u64;
    let row = ROW_BYTES_BESIDES_NAMES + longest(&plan.populations) + longest(&plan.starts);
    let head = trials_csv_header(plan, shard).len() as u64;
    2 * (head + plan.shard_len(shard) * row) + REPORT_BYTES
}

/// Refuses a study whose output directory `dir` has fewer than `needed` bytes free (`available`;
/// `None` where the platform cannot tell): a full disk is named before the first trial, not
/// found when the results are written.
fn check_free_space(dir: &Path, needed: u64, available: Option<u64>) -> Result<(), ShardError> {
    match available {
        Some(free) if free < needed => Err(ShardError {
            path: dir.display().to_string(),
            line: 0,
            message: format!(
                "{} free on its file system, and the study writes up to {} (its journal, \
                 trials and report); free some space or choose another --out",
                shown_bytes(free),
                shown_bytes(needed)
            ),
        }),
        _ => Ok(()),
    }
}

/// Bytes in kB or MB (decimal, 3 significant digits), as a reader wants them.
fn shown_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b < 1e6 {
        format!("{:.1} kB", b / 1e3)
    } else {
        format!("{:.1} MB", b / 1e6)
    }
}

/// The journal's file name in the output directory of a run of `shard`.
pub fn journal_file_name(shard: Shard) -> String {
    if shard == Shard::WHOLE {
        "trials.partial.csv".to_string()
    } else {
        format!(
            "trials-shard-{}-of-{}.partial.csv",
            shard.index, shard.count
        )
    }
}

/// A study's journal, open for appending (module documentation).
#[derive(Debug)]
pub struct TrialJournal {
    path: PathBuf,
    plan: StudyPlan,
    file: Mutex<File>,
}

impl TrialJournal {
    /// Opens the journal of `plan`'s `shard` in `dir` (created if missing) and returns the rows
    /// a stopped run of the same plan and shard left there, in plan order (none for a new
    /// journal). A journal of another plan, a row that is not one of the shard's trials or is
    /// given twice, or a directory that cannot be written, is an error naming the path, and
    /// nothing is changed.
    pub fn open(
        dir: &Path,
        plan: &StudyPlan,
        shard: Shard,
    ) -> Result<(TrialJournal, Vec<TrialRecord>), ShardError> {
        let path = dir.join(journal_file_name(shard));
        let name = path.display().to_string();
        let error = |message: String| ShardError {
            path: name.clone(),
            line: 0,
            message,
        };
        std::fs::create_dir_all(dir).map_err(|e| ShardError {
            path: dir.display().to_string(),
            line: 0,
            message: format!("cannot create the output directory: {e}"),
        })?;
        let available = available_bytes(dir).map_err(|e| ShardError {
            path: dir.display().to_string(),
            line: 0,
            message: format!("cannot tell the free space of the output directory: {e}"),
        })?;
        check_free_space(dir, output_bytes_bound(plan, shard), available)?;
        let mut records = match std::fs::read_to_string(&path) {
            Ok(text) => read_journal(&name, &text, plan, shard)?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(error(format!("cannot be read: {e}"))),
        };
        records.sort_by_key(|r| r.key);
        // Rewritten whole (a torn last row dropped) before anything is appended to it.
        let mut text = trials_csv_header(plan, shard);
        for r in &records {
            text.push_str(&trials_csv_row(plan, r));
        }
        write_atomically(&path, text.as_bytes()).map_err(|e| error(e.source.to_string()))?;
        let file = File::options()
            .append(true)
            .open(&path)
            .map_err(|e| error(format!("cannot be opened for appending: {e}")))?;
        let journal = TrialJournal {
            path,
            plan: plan.clone(),
            file: Mutex::new(file),
        };
        Ok((journal, records))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one trial's row and waits until it is on disk.
    pub fn append(&self, record: &TrialRecord) -> Result<(), ShardError> {
        let row = trials_csv_row(&self.plan, record);
        let file = self.hold();
        (&*file)
            .write_all(row.as_bytes())
            .and_then(|()| file.sync_data())
            .map_err(|e| ShardError {
                path: self.path.display().to_string(),
                line: 0,
                message: format!("cannot append a trial: {e}"),
            })
    }

    /// Holds the journal: while the guard lives no row is being written or can be. What a
    /// signal handler takes before it ends the process, so that no row is left half-written.
    pub fn hold(&self) -> MutexGuard<'_, File> {
        self.file
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Removes the journal once the results it led to are written.
    pub fn remove(&self) -> Result<(), ShardError> {
        let _held = self.hold();
        std::fs::remove_file(&self.path).map_err(|e| ShardError {
            path: self.path.display().to_string(),
            line: 0,
            message: format!("cannot be removed: {e}"),
        })
    }
}

/// The rows of a journal of `plan`'s `shard` (module documentation): any order, each trial at
/// most once, a last line without its newline dropped.
pub fn read_journal(
    path: &str,
    text: &str,
    plan: &StudyPlan,
    shard: Shard,
) -> Result<Vec<TrialRecord>, ShardError> {
    let whole_lines = match text.rfind('\n') {
        Some(end) => &text[..=end],
        None => "",
    };
    let mut lines = whole_lines.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (theirs, their_shard, layout) = parse_trials_head(path, &mut lines)?;
    let error = |line: usize, message: String| ShardError {
        path: path.to_string(),
        line,
        message,
    };
    if theirs != *plan {
        return Err(error(
            0,
            format!(
                "a stopped run of another study: {}; use another output directory, or remove the file to start over",
                plan_differences(&theirs, plan, "this study")
            ),
        ));
    }
    if their_shard != shard {
        return Err(error(
            0,
            format!("named for shard {shard} but holds shard {their_shard}: renamed or edited"),
        ));
    }
    let mut seen = vec![false; plan.shard_len(shard) as usize];
    let mut records = Vec::new();
    for (n, line) in lines {
        let record = parse_trials_row(path, plan, layout, n, line)?;
        let j = plan
            .index_of(record.key)
            .filter(|j| j % shard.count == shard.index - 1)
            .ok_or_else(|| error(n, format!("a trial that is not one of shard {shard}'s")))?;
        let slot = &mut seen[(j / shard.count) as usize];
        if std::mem::replace(slot, true) {
            return Err(error(
                n,
                "a trial given twice: the file is edited".to_string(),
            ));
        }
        records.push(record);
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::Method;
    use crate::runtime::FaultKind;
    use crate::sim::PlantBackend;
    use crate::studies::feasibility::TrialKey;

    fn plan(population: &str, start: &str) -> StudyPlan {
        StudyPlan {
            scenario: "scenarios/a-door.toml".into(),
            profiles: vec!["operators/a.toml".into()],
            populations: vec![population.into()],
            operators: 200,
            seed: u64::MAX,
            starts: vec![start.into()],
            time_limit_s: 1e6,
            plant: PlantBackend::Rapier,
        }
    }

    /// The bound holds for the longest row the trials CSV can carry: every number at its
    /// widest, the longest fault name, long names.
    #[test]
    fn the_output_bound_covers_the_widest_rows() {
        for (population, start) in [
            ("e", "l"),
            ("a-population-named-at-length", "far-left-start"),
        ] {
            let plan = plan(population, start);
            let widest = TrialRecord {
                key: TrialKey {
                    population: 0,
                    operator: 200,
                    start: 0,
                    method: Method::Assisted,
                },
                seed: u64::MAX,
                completed: false,
                time_on_task_ms: 1_000_000_000,
                attempts: 1_000_000,
                failures: [250_000; 4],
                fell_back_to_dc: true,
                fell: true,
                max_opening: "-3.141593".into(),
                fault: Some(FaultKind::ControllerFailed),
            };
            let row = trials_csv_row(&plan, &widest).len() as u64;
            let names = (population.len() + start.len()) as u64;
            assert!(row <= ROW_BYTES_BESIDES_NAMES + names, "{row} bytes");
            let bound = output_bytes_bound(&plan, Shard::WHOLE);
            let trials = plan.shard_len(Shard::WHOLE);
            let head = trials_csv_header(&plan, Shard::WHOLE).len() as u64;
            assert!(bound >= 2 * (head + trials * row) + REPORT_BYTES);
        }
    }

    #[test]
    fn too_little_free_space_is_refused_naming_the_directory_and_both_sizes() {
        let dir = Path::new("/data/out");
        let e = check_free_space(dir, 5_000_000, Some(120_000)).unwrap_err();
        let message = e.to_string();
        assert!(
            message.starts_with("/data/out: 120.0 kB free")
                && message.contains("writes up to 5.0 MB"),
            "{message}"
        );
        assert!(check_free_space(dir, 5_000_000, Some(5_000_000)).is_ok());
        // A platform that cannot tell: the writes themselves will say.
        assert!(check_free_space(dir, 5_000_000, None).is_ok());
    }

    #[test]
    fn the_free_space_of_a_real_directory_is_known() {
        let dir = tempfile::tempdir().expect("temporary directory");
        let free = available_bytes(dir.path()).expect("statvfs");
        if cfg!(unix) {
            assert!(free.is_some_and(|b| b > 0), "{free:?}");
        }
        assert!(available_bytes(&dir.path().join("missing")).is_err() || cfg!(not(unix)));
    }
}
