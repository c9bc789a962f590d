//! `hopf-wheelset study slurm`: a study as a Slurm array job and a merge job that depends on
//! it. Writes `DIR/slurm/array.sbatch` (task `I` of the array runs `study run … --shard I/N
//! --out DIR/shards/I`), `DIR/slurm/merge.sbatch` (`study merge DIR/shards/* --out
//! DIR/result`) and `DIR/slurm/submit.sh`, which submits the array and then the merge with
//! `--dependency=afterok:` on it. Text only; the study is checked first, as `study run` would.

use super::study::RunArgs;
use std::path::{Path, PathBuf};

/// Single-quoted for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn absolute(p: &Path) -> Result<PathBuf, String> {
    std::path::absolute(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// The `study run` arguments of `a` (without `--out`, `--shard`, `--jobs`), paths absolute.
fn run_arguments(a: &RunArgs) -> Result<Vec<String>, String> {
    let mut v = Vec::new();
    if let Some(f) = &a.file {
        v.push(quote(&absolute(f)?.display().to_string()));
    }
    if let Some(p) = &a.params {
        v.push("--params".into());
        v.push(quote(&absolute(p)?.display().to_string()));
    }
    for s in &a.set {
        v.push("-p".into());
        v.push(quote(s));
    }
    for g in &a.grid {
        v.push(quote(&format!("--grid={g}")));
    }
    for s in &a.speeds {
        v.push("--operating-speed".into());
        v.push(format!("{s}"));
    }
    Ok(v)
}

/// Writes the three scripts for `a` in `shards` array tasks; returns their folder.
pub fn write_scripts(a: &RunArgs, shards: usize) -> Result<PathBuf, String> {
    if a.shard.is_some() {
        return Err("study slurm --shard: the array hands out the shards; give --shards N".into());
    }
    if shards == 0 {
        return Err("--shards 0: must be at least 1".into());
    }
    let spec = super::study::spec_of(a)?;
    if shards > spec.len() {
        return Err(format!(
            "--shards {shards}: the study has {} points; at most one shard per point",
            spec.len()
        ));
    }
    let out = absolute(&a.out)?;
    let dir = out.join("slurm");
    if dir.exists() {
        return Err(format!(
            "--out {}: {} exists; nothing was changed",
            a.out.display(),
            dir.display()
        ));
    }
    let bin = std::env::current_exe().map_err(|e| format!("the binary's path: {e}"))?;
    let bin = quote(&bin.display().to_string());
    let q = |p: PathBuf| quote(&p.display().to_string());
    let cpus = a.jobs.unwrap_or(1);
    let args = run_arguments(a)?.join(" ");
    let array = format!(
        "#!/bin/bash\n#SBATCH --job-name=hopf-study\n#SBATCH --array=0-{last}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --output={log}\nset -euo pipefail\ni=\"$SLURM_ARRAY_TASK_ID\"\nexec {bin} study run {args} --shard \"$i/{shards}\" --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --out {shards_dir}/\"$i\"\n",
        last = shards - 1,
        log = dir.join("shard-%a.out").display(),
        shards_dir = q(out.join("shards")),
    );
    let inputs: Vec<String> = (0..shards)
        .map(|i| q(out.join("shards").join(i.to_string())))
        .collect();
    let merge = format!(
        "#!/bin/bash\n#SBATCH --job-name=hopf-study-merge\n#SBATCH --output={log}\nset -euo pipefail\nexec {bin} study merge {} --out {}\n",
        inputs.join(" "),
        q(out.join("result")),
        log = dir.join("merge.out").display(),
    );
    let submit = "#!/bin/bash\n# Submits the array, then the merge once every task has succeeded.\nset -euo pipefail\ncd \"$(dirname \"$0\")\"\narray=$(sbatch --parsable array.sbatch)\narray=${array%%;*}\nmerge=$(sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch)\necho \"array job $array, merge job ${merge%%;*}\"\n";
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for (name, text) in [
        ("array.sbatch", array.as_str()),
        ("merge.sbatch", merge.as_str()),
        ("submit.sh", submit),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))
                .map_err(|e| format!("{}: {e}", p.display()))?;
        }
    }
    Ok(dir)
}
