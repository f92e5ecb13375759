//! The Slurm example on a real cluster: `examples/slurm/sweep.sbatch` as a 4-task job array
//! (`sbatch --wait`), then its dependent merge job; the merged sweep.csv equals the
//! in-process sweep in every column but `wall_s`.
//!
//! Needs a running Slurm (`.ci/slurm-cluster.sh start`, which `.ci/run` does), so it is
//! ignored by default: `cargo test --release --test sweep_slurm -- --ignored`.

mod common;

use std::path::Path;
use std::process::Command;

use common::BIN;

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().expect("command starts");
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// sweep.csv rows without the `wall_s` column.
fn without_wall(path: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let w = head.iter().position(|h| h == "wall_s").unwrap();
    std::iter::once(head)
        .chain(
            r.records()
                .map(|rec| rec.unwrap().iter().map(String::from).collect()),
        )
        .map(|row: Vec<String>| {
            row.into_iter()
                .enumerate()
                .filter(|(i, _)| *i != w)
                .map(|(_, v)| v)
                .collect()
        })
        .collect()
}

#[test]
#[ignore = "needs a Slurm cluster: .ci/slurm-cluster.sh start"]
fn slurm_array_and_merge_equal_the_in_process_sweep() {
    let sbatch = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/slurm/sweep.sbatch");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    common::scenario_file(dir, "base.toml", "");
    // 6 Hertz cases over 4 shards: two shards hold two cases, two hold one.
    std::fs::write(
        dir.join("study.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_km_h\"\nvalues = [30, 60, 90]\n\
         [[axis]]\nkey = \"vehicle.static_load_n\"\nvalues = [30000, 40000]\n",
    )
    .unwrap();
    run(Command::new(BIN)
        .args(["sweep", "study.toml", "--out", "local"])
        .current_dir(dir));
    let array = run(Command::new("sbatch")
        .args([
            "--parsable",
            "--wait",
            "--array=0-3",
            sbatch,
            "study.toml",
            "slurm",
        ])
        .env("RAILIMPACT", BIN)
        .current_dir(dir));
    let job = array.trim().split(';').next().unwrap().to_string();
    assert!(job.parse::<u64>().is_ok(), "sbatch printed {array:?}");
    run(Command::new("sbatch")
        .args([
            "--wait",
            &format!("--dependency=afterany:{job}"),
            sbatch,
            "study.toml",
            "slurm",
        ])
        .env("RAILIMPACT", BIN)
        .current_dir(dir));
    for i in 0..4 {
        assert!(
            dir.join(format!("slurm/shard-{i}/sweep.csv")).exists(),
            "shard {i}"
        );
    }
    assert_eq!(
        without_wall(&dir.join("slurm/sweep.csv")),
        without_wall(&dir.join("local/sweep.csv"))
    );
}
