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
use crate::files::write_atomically;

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
