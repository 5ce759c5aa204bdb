//! The trials CSV that shards and merges go through: the plan in `#` lines, then one row per
//! trial in plan order ([`trials_csv`]); [`parse_trials_csv`] reads one back with every field
//! checked, and [`merge_shards`] joins the shards `1/n … n/n` of one plan. [`shards_in_dir`]
//! says which shards an output directory already holds and refuses one that holds another
//! study's files, so that job arrays can resubmit only the missing shards.

use std::fmt::Write as _;
use std::path::Path;

use super::plan::{MAX_OPERATORS, Shard, StudyPlan, TrialKey, TrialRecord};
use crate::operator::Method;
use crate::runtime::FaultKind;
use crate::sim::PlantBackend;

const CSV_MAGIC: &str = "# teleassist feasibility study trials";
const CSV_COLUMNS: &str = "population,operator,start,method,seed,completed,time_on_task_s,attempts,failed_attempts,missed_grasp,turned_but_latched,both,not_pushed_open,fell_back_to_dc,fell,max_opening_rad,fault";
/// The columns before `fault` was added (2026-12-24): such a file's trials had none.
const CSV_COLUMNS_WITHOUT_FAULT: &str = "population,operator,start,method,seed,completed,time_on_task_s,attempts,failed_attempts,missed_grasp,turned_but_latched,both,not_pushed_open,fell_back_to_dc,fell,max_opening_rad";

/// The plan's header fields, named and written as in the CSV (one place for the writer and for
/// the messages that say how two plans differ).
fn plan_fields(plan: &StudyPlan) -> [(&'static str, String); 8] {
    [
        ("scenario", plan.scenario.clone()),
        ("profiles", plan.profiles.join(" ")),
        ("populations", plan.populations.join(" ")),
        ("operators", plan.operators.to_string()),
        ("seed", plan.seed.to_string()),
        ("starts", plan.starts.join(" ")),
        ("time_limit_s", plan.time_limit_s.to_string()),
        ("plant", plan.plant.to_string()),
    ]
}

/// How plan `theirs` differs from plan `ours`, field by field (`seed 2 where OURS has 1, …`,
/// `ours` naming the second); empty when they are the same plan.
pub fn plan_differences(theirs: &StudyPlan, ours: &StudyPlan, ours_name: &str) -> String {
    let shown = |v: &str| {
        if v.is_empty() || v.contains(char::is_whitespace) {
            format!("{v:?}")
        } else {
            v.to_string()
        }
    };
    plan_fields(theirs)
        .into_iter()
        .zip(plan_fields(ours))
        .filter(|((_, a), (_, b))| a != b)
        .map(|((name, a), (_, b))| {
            format!("{name} {} where {ours_name} has {}", shown(&a), shown(&b))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The rows of `records` (plan order) as CSV, the plan and the shard in `#` lines before.
pub fn trials_csv(plan: &StudyPlan, shard: Shard, records: &[TrialRecord]) -> String {
    let mut s = trials_csv_header(plan, shard);
    for r in records {
        s.push_str(&trials_csv_row(plan, r));
    }
    s
}

/// The lines before the rows: the plan and the shard, then the column names.
pub(super) fn trials_csv_header(plan: &StudyPlan, shard: Shard) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_MAGIC}");
    for (name, value) in plan_fields(plan) {
        let _ = writeln!(s, "# {name} = {value}");
    }
    let _ = writeln!(s, "# shard = {shard}");
    let _ = writeln!(s, "{CSV_COLUMNS}");
    s
}

/// One trial's row, its newline included.
pub fn trials_csv_row(plan: &StudyPlan, r: &TrialRecord) -> String {
    let flag = |b: bool| if b { "yes" } else { "no" };
    format!(
        "{},{},{},{},{},{},{}.{:03},{},{},{},{},{},{},{},{},{},{}\n",
        plan.populations[r.key.population],
        r.key.operator,
        plan.starts[r.key.start],
        r.key.method.name(),
        r.seed,
        flag(r.completed),
        r.time_on_task_ms / 1000,
        r.time_on_task_ms % 1000,
        r.attempts,
        r.failed(),
        r.failures[0],
        r.failures[1],
        r.failures[2],
        r.failures[3],
        flag(r.fell_back_to_dc),
        flag(r.fell),
        r.max_opening,
        r.fault.map_or("none", FaultKind::name)
    )
}

/// A problem with a shard file, at a line (1-based; 0: the file as a whole).
#[derive(Debug, thiserror::Error)]
#[error("{path}{}: {message}", if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct ShardError {
    pub path: String,
    pub line: usize,
    pub message: String,
}

/// Reads a `trials.csv` (whole or shard): its plan, shard and rows.
pub fn parse_trials_csv(
    path: &str,
    text: &str,
) -> Result<(StudyPlan, Shard, Vec<TrialRecord>), ShardError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (plan, shard, layout) = parse_trials_head(path, &mut lines)?;
    let mut records = Vec::new();
    for (n, line) in lines {
        records.push(parse_trials_row(path, &plan, layout, n, line)?);
    }
    let error = |line: usize, message: String| ShardError {
        path: path.to_string(),
        line,
        message,
    };
    let expected = plan.shard_len(shard);
    // The length first: with it equal to the shard's, every index below is a trial of the plan.
    let in_order = || {
        records
            .iter()
            .enumerate()
            .all(|(i, r)| r.key == plan.key_at(shard.index - 1 + i as u64 * shard.count))
    };
    if records.len() as u64 != expected || !in_order() {
        return Err(error(
            0,
            format!(
                "holds {} trials; shard {shard} of its plan holds {expected} (in plan order): the file is incomplete or edited",
                records.len(),
            ),
        ));
    }
    Ok((plan, shard, records))
}

/// The lines before the rows, numbered from 1: the plan, the shard and the column names.
pub(super) fn parse_trials_head<'a>(
    path: &str,
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
) -> Result<(StudyPlan, Shard, Layout), ShardError> {
    let error = |line: usize, message: String| ShardError {
        path: path.to_string(),
        line,
        message,
    };
    let mut next = |what: &str| {
        lines
            .next()
            .ok_or_else(|| error(0, format!("ends before {what}")))
    };
    let (n, magic) = next("its first line")?;
    if magic != CSV_MAGIC {
        return Err(error(
            n,
            format!("expected {CSV_MAGIC:?}: not a file written by `teleassist study`"),
        ));
    }
    let mut header = |name: &str| -> Result<(usize, String), ShardError> {
        let (n, line) = next(&format!("`# {name} = …`"))?;
        line.strip_prefix("# ")
            .and_then(|l| l.split_once(" = "))
            .filter(|(k, _)| *k == name)
            .map(|(_, v)| (n, v.to_string()))
            .ok_or_else(|| error(n, format!("expected `# {name} = …`, found {line:?}")))
    };
    let words = |v: &str| v.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    let scenario = header("scenario")?.1;
    let profiles = words(&header("profiles")?.1);
    let populations = words(&header("populations")?.1);
    let (n, v) = header("operators")?;
    let operators = v
        .parse()
        .map_err(|e| error(n, format!("operators {v:?}: {e}")))?;
    let (n, v) = header("seed")?;
    let seed = v
        .parse()
        .map_err(|e| error(n, format!("seed {v:?}: {e}")))?;
    let starts = words(&header("starts")?.1);
    let (n, v) = header("time_limit_s")?;
    let time_limit_s: f64 = v
        .parse()
        .map_err(|e| error(n, format!("time_limit_s {v:?}: {e}")))?;
    let (n, v) = header("plant")?;
    let plant = PlantBackend::from_name(&v)
        .ok_or_else(|| error(n, format!("plant {v:?}: expected rapier or mujoco")))?;
    let (n, v) = header("shard")?;
    let shard = Shard::parse(&v).map_err(|e| error(n, format!("shard {v:?}: {e}")))?;
    if populations.is_empty() || populations.len() != profiles.len() {
        return Err(error(
            0,
            format!(
                "{} populations for {} profiles: expected one population per profile",
                populations.len(),
                profiles.len()
            ),
        ));
    }
    if starts.is_empty()
        || !(time_limit_s.is_finite() && time_limit_s > 0.0)
        || !(1..=MAX_OPERATORS).contains(&operators)
    {
        return Err(error(
            0,
            format!(
                "expected at least one start, 1..={MAX_OPERATORS} operators and a positive time limit"
            ),
        ));
    }
    let plan = StudyPlan {
        scenario,
        profiles,
        populations,
        operators,
        seed,
        starts,
        time_limit_s,
        plant,
    };
    let (n, columns) = next("the column names")?;
    let layout = match columns {
        CSV_COLUMNS => Layout::WithFault,
        CSV_COLUMNS_WITHOUT_FAULT => Layout::WithoutFault,
        _ => return Err(error(n, format!("expected the columns {CSV_COLUMNS:?}"))),
    };
    Ok((plan, shard, layout))
}

/// Which columns a trials CSV has: today's, or those before the `fault` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Layout {
    WithFault,
    WithoutFault,
}

/// Row `line` (at line `n`) of a trials CSV of `plan` in `layout`, every field checked against
/// the plan.
pub(super) fn parse_trials_row(
    path: &str,
    plan: &StudyPlan,
    layout: Layout,
    n: usize,
    line: &str,
) -> Result<TrialRecord, ShardError> {
    let error = |line: usize, message: String| ShardError {
        path: path.to_string(),
        line,
        message,
    };
    let fields: Vec<&str> = line.split(',').collect();
    let count = match layout {
        Layout::WithFault => 17,
        Layout::WithoutFault => 16,
    };
    if fields.len() != count {
        return Err(error(
            n,
            format!("expected {count} fields, found {}", fields.len()),
        ));
    }
    let field = |i: usize| fields[i];
    let bad = |i: usize, expected: &str| {
        let name = CSV_COLUMNS.split(',').nth(i).unwrap_or("?");
        error(n, format!("{name} {:?}: expected {expected}", fields[i]))
    };
    let index = |i: usize, names: &[String]| {
        names
            .iter()
            .position(|x| x == field(i))
            .ok_or_else(|| bad(i, &format!("one of {}", names.join(", "))))
    };
    let number = |i: usize| field(i).parse::<usize>().map_err(|_| bad(i, "a count"));
    let flag = |i: usize| match field(i) {
        "yes" => Ok(true),
        "no" => Ok(false),
        _ => Err(bad(i, "yes or no")),
    };
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    let time_on_task_ms = field(6)
        .split_once('.')
        .filter(|(s, ms)| digits(s) && digits(ms) && ms.len() == 3)
        .and_then(|(s, ms)| {
            s.parse::<u64>()
                .ok()?
                .checked_mul(1000)?
                .checked_add(ms.parse::<u64>().ok()?)
        })
        .ok_or_else(|| bad(6, "seconds with 3 decimals"))?;
    let operator = field(1)
        .parse::<u64>()
        .ok()
        .filter(|&i| (1..=plan.operators).contains(&i))
        .ok_or_else(|| bad(1, &format!("an operator 1..={}", plan.operators)))?;
    // A trial ends at the time limit at the latest (the limit rounded as the times are).
    if time_on_task_ms as f64 > (plan.time_limit_s * 1000.0).round() {
        return Err(bad(
            6,
            &format!("at most the time limit, {} s", plan.time_limit_s),
        ));
    }
    let max_opening = field(15);
    if !max_opening
        .parse::<f64>()
        .is_ok_and(|a| a.is_finite() && a >= 0.0)
    {
        return Err(bad(15, "a finite angle ≥ 0"));
    }
    let failures = [number(9)?, number(10)?, number(11)?, number(12)?];
    let total = failures
        .iter()
        .try_fold(0usize, |sum, &k| sum.checked_add(k));
    let failed = number(8)?;
    if total != Some(failed) {
        return Err(bad(8, "the sum of the four kinds"));
    }
    // Every failed attempt was an attempt, and at most the last one was not a failure.
    let attempts = number(7)?;
    let most = failed.saturating_add(1);
    if !(failed..=most).contains(&attempts) {
        return Err(bad(
            7,
            &format!("{failed} or {most} (the failed attempts or one more)"),
        ));
    }
    // The field count is the layout's: a file without the column had no faults.
    let fault = match fields.get(16).copied() {
        None | Some("none") => None,
        Some(name) => Some(FaultKind::parse(name).ok_or_else(|| {
            let names: Vec<&str> = FaultKind::ALL.iter().map(|k| k.name()).collect();
            bad(16, &format!("none, {}", names.join(", ")))
        })?),
    };
    let key = TrialKey {
        population: index(0, &plan.populations)?,
        operator,
        start: index(2, &plan.starts)?,
        method: Method::parse(field(3)).ok_or_else(|| bad(3, "DC or DC-AA"))?,
    };
    let seed = plan.trial_seed(key);
    if field(4).parse::<u64>().ok() != Some(seed) {
        return Err(bad(
            4,
            &format!("{seed}, the seed the plan gives this trial"),
        ));
    }
    Ok(TrialRecord {
        key,
        seed,
        completed: flag(5)?,
        time_on_task_ms,
        attempts,
        failures,
        fell_back_to_dc: flag(13)?,
        fell: flag(14)?,
        max_opening: max_opening.to_string(),
        fault,
    })
}

/// Merges the shards `1/n … n/n` of one plan (any order) into the plan's rows.
pub fn merge_shards(
    shards: &[(String, String)],
) -> Result<(StudyPlan, Vec<TrialRecord>), ShardError> {
    let whole = |message: String| ShardError {
        path: shards.first().map_or_else(String::new, |(p, _)| p.clone()),
        line: 0,
        message,
    };
    let mut parsed = Vec::new();
    for (path, text) in shards {
        parsed.push((path, parse_trials_csv(path, text)?));
    }
    let Some((first_path, (plan, first, _))) = parsed.first() else {
        return Err(whole("no shard files given".into()));
    };
    let (plan, count) = (plan.clone(), first.count);
    for (path, (other, shard, _)) in &parsed {
        if *other != plan {
            return Err(ShardError {
                path: path.to_string(),
                line: 0,
                message: format!(
                    "a shard of another study than {first_path}: {}",
                    plan_differences(other, &plan, first_path)
                ),
            });
        }
        if shard.count != count {
            return Err(ShardError {
                path: path.to_string(),
                line: 0,
                message: format!(
                    "shard {shard} of the study split {} ways; {first_path} splits it {count} ways",
                    shard.count
                ),
            });
        }
    }
    let mut given: Vec<Vec<&str>> = vec![Vec::new(); count as usize];
    for (path, (_, shard, _)) in &parsed {
        given[(shard.index - 1) as usize].push(path);
    }
    let missing: Vec<u64> = (1..=count)
        .filter(|&k| given[(k - 1) as usize].is_empty())
        .collect();
    let mut problems = Vec::new();
    if missing.len() > 10 {
        problems.push(format!("missing {} of {count}", index_ranges(&missing)));
    } else if !missing.is_empty() {
        let names: Vec<String> = missing.iter().map(|k| format!("{k}/{count}")).collect();
        problems.push(format!("missing {}", names.join(", ")));
    }
    for (k, paths) in given.iter().enumerate() {
        if paths.len() > 1 {
            problems.push(format!(
                "{}/{count} given {} times ({})",
                k + 1,
                paths.len(),
                paths.join(", ")
            ));
        }
    }
    if !problems.is_empty() {
        return Err(whole(format!(
            "expected shards 1/{count} … {count}/{count} once each: {}",
            problems.join("; ")
        )));
    }
    let mut records: Vec<TrialRecord> = parsed.into_iter().flat_map(|(_, (_, _, r))| r).collect();
    records.sort_by_key(|r| r.key);
    Ok((plan, records))
}

/// The file `study --shard k/n` writes in its output directory: `trials-shard-K-of-N.csv`.
pub fn shard_file_name(shard: Shard) -> String {
    format!("trials-shard-{}-of-{}.csv", shard.index, shard.count)
}

/// The shard a file name is written for by [`shard_file_name`], if it is one.
pub fn shard_of_file_name(name: &str) -> Option<Shard> {
    let (k, n) = name
        .strip_prefix("trials-shard-")?
        .strip_suffix(".csv")?
        .split_once("-of-")?;
    let shard = Shard::parse(&format!("{k}/{n}")).ok()?;
    // Only the exact spelling: `trials-shard-01-of-4.csv` is not what a study writes.
    (shard_file_name(shard) == name).then_some(shard)
}

/// Indices as ranges, the way `sbatch --array` takes them: `1-3,5,7-8`.
pub fn index_ranges(indices: &[u64]) -> String {
    let mut ranges: Vec<(u64, u64)> = Vec::new();
    for &i in indices {
        match ranges.last_mut() {
            Some((_, last)) if *last + 1 == i => *last = i,
            _ => ranges.push((i, i)),
        }
    }
    ranges
        .iter()
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// The shards of `plan` split `count` ways that the output directory `dir` already holds
/// (ascending; none when `dir` does not exist). Every shard file there and a merged
/// `trials.csv` must be this plan's, and each shard file must hold the shard its name says:
/// a directory holding another study's files (or this study split another number of ways) is
/// an error naming the file and how it differs, before anything runs or is written. With
/// `count` `None` any split of this plan is accepted (a merge's output directory).
pub fn shards_in_dir(
    dir: &Path,
    plan: &StudyPlan,
    count: Option<u64>,
) -> Result<Vec<u64>, ShardError> {
    let error = |path: &Path, message: String| ShardError {
        path: path.display().to_string(),
        line: 0,
        message,
    };
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(error(dir, format!("cannot list the directory: {e}"))),
    };
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| error(dir, format!("cannot list the directory: {e}")))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let shard = if name == "trials.csv" {
            Shard::WHOLE
        } else if let Some(shard) = shard_of_file_name(&name) {
            shard
        } else {
            continue;
        };
        files.push((name, shard));
    }
    // Sorted, so that of several bad files the same one is named every time: shards first.
    files.sort_by_key(|(name, shard)| {
        (
            *shard == Shard::WHOLE,
            shard.count,
            shard.index,
            name.clone(),
        )
    });
    let mut present = Vec::new();
    for (name, named) in files {
        let path = dir.join(&name);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| error(&path, format!("cannot be read: {e}")))?;
        let (theirs, shard, _) = parse_trials_csv(&path.display().to_string(), &text)?;
        let is_results = name == "trials.csv";
        if theirs != *plan {
            let what = if is_results {
                "the results of another study"
            } else {
                "a shard of another study"
            };
            return Err(error(
                &path,
                format!(
                    "{what}: {}; use another output directory, or remove that study's files",
                    plan_differences(&theirs, plan, "this study"),
                ),
            ));
        }
        if is_results {
            continue;
        }
        if shard != named {
            return Err(error(
                &path,
                format!("named for shard {named} but holds shard {shard}: renamed or edited"),
            ));
        }
        match count {
            Some(count) if shard.count != count => {
                return Err(error(
                    &path,
                    format!(
                        "shard {shard} of this study split {} ways, not {count}; use another output directory, or remove the {}-way shards",
                        shard.count, shard.count
                    ),
                ));
            }
            _ => present.push(shard.index),
        }
    }
    present.sort_unstable();
    present.dedup();
    Ok(present)
}
