//! Shared helpers of the integration tests: one GPU context for the whole binary.

use maglev_bif::gpu::Context;
use maglev_bif::model::Params;
use std::sync::OnceLock;

/// The process-wide GPU context (lavapipe on machines without a GPU). Sets
/// `XDG_RUNTIME_DIR` to a private temporary folder first so Mesa stays quiet.
pub fn gpu() -> &'static Context {
    static CTX: OnceLock<Context> = OnceLock::new();
    CTX.get_or_init(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            use std::os::unix::fs::DirBuilderExt;
            let dir = std::env::temp_dir().join(format!("maglev-bif-xdg-{}", std::process::id()));
            let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
        Context::open(None).unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
    })
}

/// The default parameter set (MODEL.md §6) with `(name, value)` overrides.
pub fn params(set: &[(&str, f64)]) -> Params {
    let mut p = Params::default();
    for &(name, value) in set {
        p.set(name, value, name).unwrap();
    }
    p
}
