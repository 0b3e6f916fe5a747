//! The data a figure leaves behind, read by the tools a researcher uses: every scene of
//! `scenes/` rendered at reduced size through the binary, then `tests/python/check_data.py`
//! reads every CSV with numpy and pandas and every data file with xarray, checks the
//! coordinates of the bifurcation diagrams and chaos maps against the scenes' axes, and
//! re-plots one diagram with matplotlib.

use crate::scenes::{reduction, scene_files, table_of};
use std::path::PathBuf;
use std::process::Command;

/// Whether python3 with the modules the check needs is there. Under CI (CI=true, where
/// `.ci/run` installs them) their absence fails the test; elsewhere it skips loudly.
fn python_ready() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import numpy, pandas, xarray, zarr, matplotlib"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but python3 with numpy, pandas, xarray, zarr and matplotlib is missing \
             (.ci/run installs them)"
        );
        eprintln!(
            "SKIPPED data_files: python3 with numpy, pandas, xarray, zarr>=3 and matplotlib is \
             not installed (pip install numpy pandas xarray 'zarr>=3' matplotlib)"
        );
    }
    ok
}

/// Oracle: the scene files (axes, parameters), MODEL.md's units and the `.npy` files,
/// as read by numpy, pandas, xarray and matplotlib (see the script's docstring).
#[test]
fn every_csv_and_data_file_reads_in_numpy_pandas_and_xarray() {
    if !python_ready() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("maglev-bif-data-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("out");
    let mut manifest = vec![];
    for path in scene_files() {
        let table = table_of(&path);
        let set = reduction(&table);
        let mut args: Vec<String> = vec!["render".into(), "--quiet".into(), "--backend".into()];
        args.extend(["cpu".into(), "--out".into(), out.display().to_string()]);
        args.push(path.display().to_string());
        for s in &set {
            args.extend(["--set".into(), s.clone()]);
        }
        let run = Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
            .args(&args)
            .output()
            .expect("the binary starts");
        assert!(
            run.status.success(),
            "{}: {}",
            path.display(),
            String::from_utf8_lossy(&run.stderr)
        );
        manifest.push(serde_json::json!({
            "scene": path.display().to_string(),
            "stem": table["output"].as_str().expect("output"),
            "kind": table["plot"]["kind"].as_str().expect("plot.kind"),
            "set": set,
        }));
    }
    let manifest_path = dir.join("manifest.json");
    std::fs::write(&manifest_path, serde_json::to_string(&manifest).unwrap()).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/python/check_data.py");
    let check = Command::new("python3")
        .arg(&script)
        .arg(&out)
        .arg(&manifest_path)
        .output()
        .expect("python3 starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(check.status.success(), "{text}");
    assert!(text.contains("ok re-plot"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}
