//! Shader assemblies against naga (no adapter needed): they validate, the f64 build holds no
//! f32 arithmetic, and the records and constants match their Rust twins.

use maglev_bif::engine::Precision;
use maglev_bif::gpu::layout::{self, Header, LyapHeader, TangentTrack, Track};
use maglev_bif::gpu::shader::{all_sources, lyapunov_source, orbit_source};
use maglev_bif::model::{Variant, DIVERGENCE_BOUND, NP};
use maglev_bif::sweep::Observable;
use naga::valid::{Capabilities, ValidationFlags, Validator};

fn parse(src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

/// Oracle: naga's WGSL front end and validator.
#[test]
fn every_shader_assembly_validates() {
    for (name, src) in all_sources() {
        let module = parse(&src);
        Validator::new(ValidationFlags::all(), Capabilities::FLOAT64)
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
    }
}

fn float_widths(module: &naga::Module) -> Vec<u8> {
    let mut widths = Vec::new();
    for (_, ty) in module.types.iter() {
        let scalar = match ty.inner {
            naga::TypeInner::Scalar(s) => Some(s),
            naga::TypeInner::Vector { scalar, .. } | naga::TypeInner::Matrix { scalar, .. } => {
                Some(scalar)
            }
            _ => None,
        };
        if let Some(s) = scalar.filter(|s| s.kind == naga::ScalarKind::Float) {
            widths.push(s.width);
        }
    }
    let mut literal = |e: &naga::Expression| match e {
        naga::Expression::Literal(naga::Literal::F32(_)) => widths.push(4),
        naga::Expression::Literal(naga::Literal::F64(_)) => widths.push(8),
        _ => {}
    };
    module
        .global_expressions
        .iter()
        .for_each(|(_, e)| literal(e));
    for (_, f) in module.functions.iter() {
        f.expressions.iter().for_each(|(_, e)| literal(e));
    }
    for ep in &module.entry_points {
        ep.function.expressions.iter().for_each(|(_, e)| literal(e));
    }
    widths
}

/// Oracle: naga's typed IR. An untyped literal that concretised to f32 inside the f64 build
/// would silently lose precision; there must be none (and no f64 in the f32 build).
#[test]
fn each_precision_uses_only_its_own_float_type() {
    for variant in [Variant::Linearized, Variant::Full] {
        for source in [orbit_source, lyapunov_source] {
            let w32 = float_widths(&parse(&source(Precision::F32, variant, 4)));
            let w64 = float_widths(&parse(&source(Precision::F64, variant, 4)));
            assert!(
                !w32.is_empty() && w32.iter().all(|&w| w == 4),
                "f32 build: {w32:?}"
            );
            assert!(
                !w64.is_empty() && w64.iter().all(|&w| w == 8),
                "f64 build: {w64:?}"
            );
        }
    }
}

/// Oracle: naga's typed IR and GPU_NOTES.md (lavapipe's f64 cos, sin, exp, log, pow return
/// garbage): no f64 build calls a transcendental function, and the detector sees the ones
/// an f32 build of a test snippet calls.
#[test]
fn f64_builds_call_no_transcendental() {
    use naga::MathFunction as M;
    fn transcendentals(module: &naga::Module) -> Vec<naga::MathFunction> {
        let mut found = Vec::new();
        let mut scan = |f: &naga::Function| {
            for (_, e) in f.expressions.iter() {
                if let naga::Expression::Math { fun, .. } = e {
                    let bad = !matches!(
                        fun,
                        M::Abs
                            | M::Min
                            | M::Max
                            | M::Sqrt
                            | M::InverseSqrt
                            | M::Dot
                            | M::Fma
                            | M::Floor
                            | M::Ceil
                            | M::Round
                            | M::Trunc
                            | M::Clamp
                    );
                    if bad {
                        found.push(*fun);
                    }
                }
            }
        };
        module.functions.iter().for_each(|(_, f)| scan(f));
        module.entry_points.iter().for_each(|ep| scan(&ep.function));
        found
    }
    let probe = "fn f(x: f32) -> f32 { return cos(x) + exp(x) + sqrt(x); }";
    assert_eq!(transcendentals(&parse(probe)), vec![M::Cos, M::Exp]);
    for variant in [Variant::Linearized, Variant::Full] {
        for lanes in [1, 4] {
            for source in [orbit_source, lyapunov_source] {
                let m = parse(&source(Precision::F64, variant, lanes));
                assert_eq!(transcendentals(&m), vec![], "{variant:?} lanes {lanes}");
            }
        }
    }
}

fn struct_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the shader"))
        .1;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            *span,
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
        ),
        _ => panic!("{name} is not a struct"),
    }
}

/// Oracle: naga's layout of the WGSL structs against `#[repr(C)]` Rust (size, order, offsets).
#[test]
fn header_and_track_layouts_match_rust() {
    let module = parse(&orbit_source(Precision::F32, Variant::Linearized, 1));
    let (span, members) = struct_layout(&module, "Header");
    assert_eq!(span as usize, std::mem::size_of::<Header>());
    let rust: Vec<(&str, usize)> = vec![
        ("columns", std::mem::offset_of!(Header, columns)),
        ("ics", std::mem::offset_of!(Header, ics)),
        ("instances", std::mem::offset_of!(Header, instances)),
        ("first", std::mem::offset_of!(Header, first)),
        ("param", std::mem::offset_of!(Header, param)),
        (
            "steps_per_period",
            std::mem::offset_of!(Header, steps_per_period),
        ),
        (
            "transient_periods",
            std::mem::offset_of!(Header, transient_periods),
        ),
        ("samples", std::mem::offset_of!(Header, samples)),
        ("pilot", std::mem::offset_of!(Header, pilot)),
        ("tail", std::mem::offset_of!(Header, tail)),
        ("bins", std::mem::offset_of!(Header, bins)),
        ("observable", std::mem::offset_of!(Header, observable)),
        ("i0_given", std::mem::offset_of!(Header, i0_given)),
        ("step_begin", std::mem::offset_of!(Header, step_begin)),
        ("step_end", std::mem::offset_of!(Header, step_end)),
        ("mode", std::mem::offset_of!(Header, mode)),
        ("points", std::mem::offset_of!(Header, points)),
        ("axis_first", std::mem::offset_of!(Header, axis_first)),
        ("axis_full", std::mem::offset_of!(Header, axis_full)),
        ("pad", std::mem::offset_of!(Header, pad)),
    ];
    let wgsl: Vec<(&str, usize)> = members
        .iter()
        .map(|(n, o)| (n.as_str(), *o as usize))
        .collect();
    assert_eq!(wgsl, rust);
    let (span, members) = struct_layout(&module, "Track");
    assert_eq!(span as usize, std::mem::size_of::<Track>());
    let wgsl: Vec<(&str, usize)> = members
        .iter()
        .map(|(n, o)| (n.as_str(), *o as usize))
        .collect();
    assert_eq!(
        wgsl,
        vec![
            ("status", std::mem::offset_of!(Track, status)),
            ("period", std::mem::offset_of!(Track, period)),
            ("taken", std::mem::offset_of!(Track, taken)),
            ("out_of_range", std::mem::offset_of!(Track, out_of_range)),
        ]
    );
}

/// Oracle: naga's layout of the Lyapunov kernel's structs against `#[repr(C)]` Rust.
#[test]
fn lyapunov_records_match_rust() {
    let module = parse(&lyapunov_source(Precision::F64, Variant::Full, 4));
    let names = |members: Vec<(String, u32)>| -> Vec<(String, usize)> {
        members.into_iter().map(|(n, o)| (n, o as usize)).collect()
    };
    let (span, members) = struct_layout(&module, "LyapHeader");
    assert_eq!(span as usize, std::mem::size_of::<LyapHeader>());
    let want: Vec<(String, usize)> = [
        ("ics", std::mem::offset_of!(LyapHeader, ics)),
        ("instances", std::mem::offset_of!(LyapHeader, instances)),
        ("first", std::mem::offset_of!(LyapHeader, first)),
        (
            "steps_per_period",
            std::mem::offset_of!(LyapHeader, steps_per_period),
        ),
        (
            "transient_periods",
            std::mem::offset_of!(LyapHeader, transient_periods),
        ),
        ("samples", std::mem::offset_of!(LyapHeader, samples)),
        ("ring", std::mem::offset_of!(LyapHeader, ring)),
        ("step_begin", std::mem::offset_of!(LyapHeader, step_begin)),
        ("step_end", std::mem::offset_of!(LyapHeader, step_end)),
        ("pad0", std::mem::offset_of!(LyapHeader, pad)),
        ("pad1", std::mem::offset_of!(LyapHeader, pad) + 4),
        ("pad2", std::mem::offset_of!(LyapHeader, pad) + 8),
    ]
    .map(|(n, o)| (n.to_string(), o))
    .into();
    assert_eq!(names(members), want);
    let (span, members) = struct_layout(&module, "TangentTrack");
    assert_eq!(span as usize, std::mem::size_of::<TangentTrack>());
    let want: Vec<(String, usize)> = [
        ("status", std::mem::offset_of!(TangentTrack, status)),
        ("steps", std::mem::offset_of!(TangentTrack, steps)),
        ("exponent", std::mem::offset_of!(TangentTrack, exponent)),
        ("pad", std::mem::offset_of!(TangentTrack, pad)),
    ]
    .map(|(n, o)| (n.to_string(), o))
    .into();
    assert_eq!(names(members), want);
    for (name, want) in [("CELL_LEN", layout::CELL_LEN), ("REC_LEN", layout::REC_LEN)] {
        match constant(&module, name) {
            naga::Literal::U32(v) => assert_eq!(v as usize, want, "{name}"),
            l => panic!("{name}: {l:?}"),
        }
    }
}

fn constant(module: &naga::Module, name: &str) -> naga::Literal {
    let c = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("const {name} not in the shader"))
        .1;
    match module.global_expressions[c.init] {
        naga::Expression::Literal(l) => l,
        ref e => panic!("const {name} is not a literal: {e:?}"),
    }
}

/// Oracle: the Rust constants of `gpu::layout`, `model` and `sweep::Observable`.
#[test]
fn shared_constants_match_rust() {
    let module = parse(&orbit_source(Precision::F64, Variant::Full, 2));
    let u = |name: &str| match constant(&module, name) {
        naga::Literal::U32(v) => v as usize,
        l => panic!("{name}: {l:?}"),
    };
    assert_eq!(u("NP"), NP);
    assert_eq!(u("R_I0"), layout::R_I0);
    assert_eq!(u("R_MU0"), layout::R_MU0);
    assert_eq!(u("R_TWO_PI"), layout::R_TWO_PI);
    assert_eq!(u("R_X_LO"), layout::R_X_LO);
    assert_eq!(u("R_X_HI"), layout::R_X_HI);
    assert_eq!(u("R_Y_LO"), layout::R_Y_LO);
    assert_eq!(u("R_Y_HI"), layout::R_Y_HI);
    assert_eq!(u("R_Y_SCALE"), layout::R_Y_SCALE);
    assert_eq!(u("R_ONE"), layout::R_ONE);
    assert_eq!(u("R_LEN"), layout::R_LEN);
    assert_eq!(u("TABLE_LEN"), layout::TABLE_LEN);
    assert_eq!(u("MODE_RECORD") as u32, layout::MODE_RECORD);
    assert_eq!(u("MODE_SUBTRACT") as u32, layout::MODE_SUBTRACT);
    assert_eq!(u("STATUS_RUNNING") as u32, layout::STATUS_RUNNING);
    assert_eq!(u("STATUS_DIVERGED") as u32, layout::STATUS_DIVERGED);
    assert_eq!(u("STATUS_CONTACT") as u32, layout::STATUS_CONTACT);
    assert_eq!(u("STATUS_SKIP") as u32, layout::STATUS_SKIP);
    assert_eq!(u("VARIANT"), 1);
    let names = [
        "OBS_U", "OBS_DU", "OBS_V", "OBS_DV", "OBS_X", "OBS_GAP", "OBS_Z2",
    ];
    for (o, name) in Observable::ALL.iter().zip(names) {
        assert_eq!(u(name) as u32, o.code(), "{name}");
    }
    // Parameter indices used by coeffs_from_params, against the PARAMS table names.
    for (name, p) in [
        ("P_M1", "m1"),
        ("P_M2", "m2"),
        ("P_K1", "k1"),
        ("P_K3", "k3"),
        ("P_C", "c"),
        ("P_N", "N"),
        ("P_S", "S"),
        ("P_C0", "c0"),
        ("P_G", "g"),
        ("P_KP", "kp"),
        ("P_KD", "kd"),
        ("P_KA", "ka"),
        ("P_F0", "F0"),
        ("P_OMEGA", "Omega"),
        ("P_CONTACT_MARGIN", "contact_margin"),
    ] {
        assert_eq!(
            u(name),
            maglev_bif::model::param_index(p).unwrap(),
            "{name}"
        );
    }
    match constant(&module, "DIVERGENCE_BOUND") {
        naga::Literal::F64(v) => assert_eq!(v, DIVERGENCE_BOUND),
        l => panic!("DIVERGENCE_BOUND: {l:?}"),
    }
    match constant(&module, "REAL_MAX") {
        naga::Literal::F64(v) => assert_eq!(v, f64::MAX),
        l => panic!("REAL_MAX: {l:?}"),
    }
}
