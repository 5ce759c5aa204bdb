//! The trials CSV that shards and merges go through: the plan in `#` lines, then one row per
//! trial in plan order ([`trials_csv`]); [`parse_trials_csv`] reads one back with every field
//! checked, and [`merge_shards`] joins the shards `1/n … n/n` of one plan.

use std::fmt::Write as _;

use super::plan::{MAX_OPERATORS, Shard, StudyPlan, TrialKey, TrialRecord};
use crate::operator::Method;
use crate::sim::PlantBackend;

const CSV_MAGIC: &str = "# teleassist feasibility study trials";
const CSV_COLUMNS: &str = "population,operator,start,method,seed,completed,time_on_task_s,attempts,failed_attempts,missed_grasp,turned_but_latched,both,not_pushed_open,fell_back_to_dc,fell,max_opening_rad";

/// The rows of `records` (plan order) as CSV, the plan and the shard in `#` lines before.
pub fn trials_csv(plan: &StudyPlan, shard: Shard, records: &[TrialRecord]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_MAGIC}");
    let _ = writeln!(s, "# scenario = {}", plan.scenario);
    let _ = writeln!(s, "# profiles = {}", plan.profiles.join(" "));
    let _ = writeln!(s, "# populations = {}", plan.populations.join(" "));
    let _ = writeln!(s, "# operators = {}", plan.operators);
    let _ = writeln!(s, "# seed = {}", plan.seed);
    let _ = writeln!(s, "# starts = {}", plan.starts.join(" "));
    let _ = writeln!(s, "# time_limit_s = {}", plan.time_limit_s);
    let _ = writeln!(s, "# plant = {}", plan.plant);
    let _ = writeln!(s, "# shard = {shard}");
    let _ = writeln!(s, "{CSV_COLUMNS}");
    let flag = |b: bool| if b { "yes" } else { "no" };
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}.{:03},{},{},{},{},{},{},{},{},{}",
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
            r.max_opening
        );
    }
    s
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
    let error = |line: usize, message: String| ShardError {
        path: path.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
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
    if columns != CSV_COLUMNS {
        return Err(error(n, format!("expected the columns {CSV_COLUMNS:?}")));
    }
    let mut records = Vec::new();
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 16 {
            return Err(error(
                n,
                format!("expected 16 fields, found {}", fields.len()),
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
        let time_on_task_ms = field(6)
            .split_once('.')
            .filter(|(_, ms)| ms.len() == 3)
            .and_then(|(s, ms)| Some(s.parse::<u64>().ok()? * 1000 + ms.parse::<u64>().ok()?))
            .ok_or_else(|| bad(6, "seconds with 3 decimals"))?;
        let operator = field(1)
            .parse::<u64>()
            .ok()
            .filter(|&i| (1..=plan.operators).contains(&i))
            .ok_or_else(|| bad(1, &format!("an operator 1..={}", plan.operators)))?;
        let max_opening = field(15);
        if max_opening.parse::<f64>().is_err() {
            return Err(bad(15, "a number"));
        }
        let failures = [number(9)?, number(10)?, number(11)?, number(12)?];
        if number(8)? != failures.iter().sum::<usize>() {
            return Err(bad(8, "the sum of the four kinds"));
        }
        records.push(TrialRecord {
            key: TrialKey {
                population: index(0, &plan.populations)?,
                operator,
                start: index(2, &plan.starts)?,
                method: Method::parse(field(3)).ok_or_else(|| bad(3, "DC or DC-AA"))?,
            },
            seed: field(4).parse().map_err(|_| bad(4, "a seed"))?,
            completed: flag(5)?,
            time_on_task_ms,
            attempts: number(7)?,
            failures,
            fell_back_to_dc: flag(13)?,
            fell: flag(14)?,
            max_opening: max_opening.to_string(),
        });
    }
    let expected = plan.shard_len(shard);
    let in_order = records
        .iter()
        .enumerate()
        .all(|(i, r)| r.key == plan.key_at(shard.index - 1 + i as u64 * shard.count));
    if records.len() as u64 != expected || !in_order {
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
    let Some((_, (plan, first, _))) = parsed.first() else {
        return Err(whole("no shard files given".into()));
    };
    let (plan, count) = (plan.clone(), first.count);
    for (path, (other, shard, _)) in &parsed {
        if *other != plan {
            return Err(ShardError {
                path: path.to_string(),
                line: 0,
                message: "its plan (scenario, profiles, operators, seed, starts or time limit) differs from the first shard's".into(),
            });
        }
        if shard.count != count {
            return Err(ShardError {
                path: path.to_string(),
                line: 0,
                message: format!("shard {shard} of a study split {count} ways"),
            });
        }
    }
    let mut indices: Vec<u64> = parsed.iter().map(|(_, (_, s, _))| s.index).collect();
    indices.sort_unstable();
    if indices != (1..=count).collect::<Vec<_>>() {
        return Err(whole(format!(
            "expected shards 1/{count} … {count}/{count} once each, found {}",
            indices
                .iter()
                .map(|i| format!("{i}/{count}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let mut records: Vec<TrialRecord> = parsed.into_iter().flat_map(|(_, (_, _, r))| r).collect();
    records.sort_by_key(|r| r.key);
    Ok((plan, records))
}
