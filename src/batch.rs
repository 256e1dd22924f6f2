//! `compound-sitl batch FILES... [--seeds N] [--shard I/N] [--jobs J]`: a campaign of scenario
//! runs (each scenario with N turbulence seeds), in parallel, one JSON line per run in a fixed
//! order. `--shard I/N` keeps the runs whose index is I modulo N, so that any job scheduler (a
//! CI matrix, Slurm or Kubernetes array jobs) splits a campaign with no coordinator: the
//! shards' lines together are exactly the unsharded campaign's. `batch merge FILES...` puts
//! the shards' lines back in run order (each line carries its `run` index) and checks that
//! every run is there once.

use crate::cli::{BatchArgs, BatchMergeArgs};
use crate::{progress, scenario_command, scenario_output};
use anyhow::{Context, Result, bail};
use compound_sitl::scenario::{self, Scenario};
use std::io::Write;
use std::time::Instant;

/// A shard `I/N`: this job runs the items with index ≡ I (mod N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with 0 ≤ I < N.
    pub fn parse(text: &str) -> Result<Self> {
        let (i, n) = text
            .split_once('/')
            .with_context(|| format!("--shard {text}: expected I/N, e.g. 0/4"))?;
        let index: usize = i
            .trim()
            .parse()
            .with_context(|| format!("--shard {text}: I"))?;
        let count: usize = n
            .trim()
            .parse()
            .with_context(|| format!("--shard {text}: N"))?;
        if count == 0 || index >= count {
            bail!("--shard {text}: needs N ≥ 1 and 0 ≤ I < N");
        }
        Ok(Self { index, count })
    }

    /// Whether item `k` of the campaign belongs to this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

/// One run of the campaign: its index, the scenario and a seed, and the index of its setup
/// (aircraft, gains, LPV model: prepared once per distinct aircraft and plant).
#[derive(Debug, Clone)]
struct Job {
    index: usize,
    scenario: Scenario,
    seed: u64,
    setup: usize,
}

/// The campaign's runs in order: every scenario, each with seeds base, base+1, …
fn campaign(scenarios: &[Scenario], seeds: u64) -> Vec<(Scenario, u64)> {
    scenarios
        .iter()
        .flat_map(|s| (0..seeds).map(move |k| (s.clone(), s.seed.wrapping_add(k))))
        .collect()
}

pub fn run(args: &BatchArgs) -> Result<()> {
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard { index: 0, count: 1 },
    };
    let scenarios = args
        .scenarios
        .iter()
        .map(|s| scenario::load(s))
        .collect::<Result<Vec<_>>>()?;
    // One setup per distinct (aircraft, plant): the LPV model is built or read once.
    let mut keys: Vec<(String, compound_sitl::flight::PlantKind)> = Vec::new();
    let mut setups = Vec::new();
    let mut jobs: Vec<Job> = Vec::new();
    for (index, (scenario, seed)) in campaign(&scenarios, args.seeds).into_iter().enumerate() {
        if !shard.owns(index) {
            continue;
        }
        let key = (
            scenario_command::aircraft_name(&args.plant, &scenario),
            args.plant.plant.unwrap_or(scenario.plant),
        );
        let setup = match keys.iter().position(|k| *k == key) {
            Some(i) => i,
            None => {
                setups.push(scenario_command::prepare(&args.plant, &scenario, 0)?);
                keys.push(key);
                setups.len() - 1
            }
        };
        jobs.push(Job {
            index,
            scenario,
            seed,
            setup,
        });
    }
    let threads = args.jobs.unwrap_or_else(sim::parallel::available_threads);
    let pb = progress::bar(jobs.len(), "batch");
    let results = sim::parallel::chunked(&jobs, threads, |chunk| {
        chunk
            .iter()
            .map(|job| {
                let line = run_one(&setups[job.setup], job);
                pb.inc(1);
                line
            })
            .collect()
    });
    pb.finish_and_clear();
    let mut out: Box<dyn Write> = match &args.output {
        Some(p) => {
            Box::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?)
        }
        None => Box::new(std::io::stdout().lock()),
    };
    let mut failed = 0;
    for r in &results {
        let (passed, line) = r;
        failed += usize::from(!passed);
        writeln!(out, "{line}")?;
    }
    eprintln!(
        "{} runs, {} passed, {} failed",
        results.len(),
        results.len() - failed,
        failed
    );
    if failed > 0 {
        bail!("{failed} of {} runs failed", results.len());
    }
    Ok(())
}

/// The campaign's lines from its shards' `texts` (name, text): every line's `run` index once,
/// from 0 without a gap, in run order, each line as it was written. Returns them with the
/// number of failed runs.
pub fn merge_lines(texts: &[(String, String)]) -> Result<(Vec<String>, usize)> {
    let mut runs: Vec<(u64, bool, String, String)> = Vec::new();
    for (name, text) in texts {
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let v: serde_json::Value = serde_json::from_str(line)
                .with_context(|| format!("{name} line {}: not JSON", n + 1))?;
            let run = v["run"]
                .as_u64()
                .with_context(|| format!("{name} line {}: no \"run\" index", n + 1))?;
            let passed = v["passed"].as_bool().unwrap_or(false);
            runs.push((
                run,
                passed,
                line.to_string(),
                format!("{name} line {}", n + 1),
            ));
        }
    }
    runs.sort_by_key(|r| r.0);
    for pair in runs.windows(2) {
        if pair[0].0 == pair[1].0 {
            bail!(
                "run {} is in {} and {}: a shard given twice?",
                pair[0].0,
                pair[0].3,
                pair[1].3
            );
        }
    }
    let missing: Vec<u64> = {
        let have: Vec<u64> = runs.iter().map(|r| r.0).collect();
        let last = have.last().copied().unwrap_or(0);
        (0..=last)
            .filter(|k| have.binary_search(k).is_err())
            .collect()
    };
    if !missing.is_empty() {
        bail!(
            "runs {missing:?} are missing ({} of {} present): a shard not given or not finished?",
            runs.len(),
            runs.len() + missing.len()
        );
    }
    let failed = runs.iter().filter(|r| !r.1).count();
    Ok((runs.into_iter().map(|r| r.2).collect(), failed))
}

/// `batch merge`: the shards' files merged into one campaign's lines; fails when a run
/// failed (after writing them), as the unsharded batch does.
pub fn merge(args: &BatchMergeArgs) -> Result<()> {
    let texts = args
        .files
        .iter()
        .map(|f| {
            std::fs::read_to_string(f)
                .with_context(|| format!("reading {}", f.display()))
                .map(|t| (f.display().to_string(), t))
        })
        .collect::<Result<Vec<_>>>()?;
    let (lines, failed) = merge_lines(&texts)?;
    let mut out: Box<dyn Write> = match &args.output {
        Some(p) => {
            Box::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?)
        }
        None => Box::new(std::io::stdout().lock()),
    };
    for line in &lines {
        writeln!(out, "{line}")?;
    }
    out.flush()?;
    eprintln!(
        "{} runs from {} files, {} passed, {} failed",
        lines.len(),
        args.files.len(),
        lines.len() - failed,
        failed
    );
    if failed > 0 {
        bail!("{failed} of {} runs failed", lines.len());
    }
    Ok(())
}

/// Flies one job; returns whether it passed and its JSON line (an error is a failed line).
fn run_one(setup: &scenario::RunSetup, job: &Job) -> (bool, String) {
    let start = Instant::now();
    let setup = scenario::RunSetup {
        seed: job.seed,
        ..setup.clone()
    };
    let result = scenario::run(&job.scenario, setup);
    let wall = start.elapsed().as_secs_f64();
    let mut value = match &result {
        Ok(run) => scenario_output::summary(run, wall),
        Err(e) => serde_json::json!({
            "scenario": job.scenario.name,
            "seed": job.seed,
            "passed": false,
            "error": format!("{e:#}"),
        }),
    };
    value["run"] = serde_json::json!(job.index);
    let passed = result.as_ref().is_ok_and(|r| r.verdict.passed);
    (passed, value.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_campaign() {
        let n = 3;
        let shards: Vec<Shard> = (0..n)
            .map(|i| Shard::parse(&format!("{i}/{n}")).unwrap())
            .collect();
        for k in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.owns(k)).count(), 1, "item {k}");
        }
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("1/0").is_err());
        assert!(Shard::parse("x").is_err());
    }

    #[test]
    fn merging_puts_the_shards_back_in_run_order_and_checks_them() {
        let line = |run: u64, passed: bool| format!("{{\"run\":{run},\"passed\":{passed}}}");
        let a = (
            "a".to_string(),
            [line(0, true), line(2, false), line(4, true)].join("\n"),
        );
        let b = (
            "b".to_string(),
            [line(1, true), line(3, true)].join("\n") + "\n",
        );
        let (lines, failed) = merge_lines(&[b.clone(), a.clone()]).unwrap();
        let want: Vec<String> = (0..5).map(|k| line(k, k != 2)).collect();
        assert_eq!(lines, want);
        assert_eq!(failed, 1);
        // A shard twice, a shard missing, a line without its index.
        let e = merge_lines(&[a.clone(), b.clone(), a.clone()]).unwrap_err();
        assert!(
            e.to_string().contains("run 0 is in a line 1 and a line 1"),
            "{e}"
        );
        let e = merge_lines(std::slice::from_ref(&a)).unwrap_err();
        assert!(e.to_string().contains("runs [1, 3] are missing"), "{e}");
        let bad = ("c".to_string(), "{\"passed\":true}".to_string());
        let e = merge_lines(&[bad]).unwrap_err();
        assert!(e.to_string().contains("c line 1"), "{e}");
    }

    #[test]
    fn seeds_count_up_from_the_scenario_seed() {
        let s = scenario::load("envelope").unwrap();
        let c = campaign(&[s], 3);
        let seeds: Vec<u64> = c.iter().map(|(_, k)| *k).collect();
        assert_eq!(seeds, vec![0, 1, 2]);
    }
}
