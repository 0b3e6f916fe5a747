//! Shader assemblies against naga (no adapter needed): they validate, the f64 build holds no
//! f32 arithmetic, and the records and constants match their Rust twins.

use maglev_bif::engine::Precision;
use maglev_bif::gpu::layout::{self, Header, LyapHeader, TangentTrack, Track};
use maglev_bif::gpu::shader::{all_sources, lyapunov_source, orbit_source};
use maglev_bif::gpu::Shape;
use maglev_bif::model::{self, Model, Variant, BUNDLED};
use naga::valid::{Capabilities, ValidationFlags, Validator};

fn bundled() -> Vec<Model> {
    BUNDLED
        .iter()
        .map(|(n, _)| model::bundled(n).unwrap())
        .collect()
}

/// `lanes` instances per invocation in workgroups of 64.
fn shape(lanes: u32) -> Shape {
    Shape {
        lanes,
        workgroup: 64,
    }
}

fn parse(src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

/// Oracle: naga's WGSL front end and validator.
#[test]
fn every_shader_assembly_validates() {
    for (name, src) in all_sources().unwrap() {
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
    for model in bundled() {
        for source in [orbit_source, lyapunov_source] {
            let w32 = float_widths(&parse(&source(Precision::F32, &model, shape(4)).unwrap()));
            let w64 = float_widths(&parse(&source(Precision::F64, &model, shape(4)).unwrap()));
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
    for model in bundled() {
        for lanes in [1, 4] {
            for source in [orbit_source, lyapunov_source] {
                let m = parse(&source(Precision::F64, &model, shape(lanes)).unwrap());
                assert_eq!(
                    transcendentals(&m),
                    vec![],
                    "{} lanes {lanes}",
                    model.name()
                );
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
    let module =
        parse(&orbit_source(Precision::F32, Variant::Linearized.model(), shape(1)).unwrap());
    let (span, members) = struct_layout(&module, "Header");
    assert_eq!(span as usize, std::mem::size_of::<Header>());
    let rust: Vec<(&str, usize)> = vec![
        ("columns", std::mem::offset_of!(Header, columns)),
        ("ics", std::mem::offset_of!(Header, ics)),
        ("instances", std::mem::offset_of!(Header, instances)),
        ("first", std::mem::offset_of!(Header, first)),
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
        ("step_begin", std::mem::offset_of!(Header, step_begin)),
        ("step_end", std::mem::offset_of!(Header, step_end)),
        ("mode", std::mem::offset_of!(Header, mode)),
        ("points", std::mem::offset_of!(Header, points)),
        ("pad0", std::mem::offset_of!(Header, pad)),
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
    let full = Variant::Full.model();
    let module = parse(&lyapunov_source(Precision::F64, full, shape(4)).unwrap());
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
    let lengths = [
        ("COLUMN_LEN", layout::column_len(full)),
        ("REC_LEN", layout::rec_len(full.n_states())),
    ];
    for (name, want) in lengths {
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

/// Oracle: the Rust constants of `gpu::layout`, the compiled model (parameter, observable
/// and event indices, divergence bound), for every bundled model.
#[test]
fn shared_constants_match_rust() {
    for m in bundled() {
        let module = parse(&orbit_source(Precision::F64, &m, shape(2)).unwrap());
        let u = |name: &str| match constant(&module, name) {
            naga::Literal::U32(v) => v as usize,
            l => panic!("{name}: {l:?}"),
        };
        assert_eq!(u("R_Y_LO"), layout::R_Y_LO);
        assert_eq!(u("R_Y_HI"), layout::R_Y_HI);
        assert_eq!(u("R_Y_SCALE"), layout::R_Y_SCALE);
        assert_eq!(u("R_ONE"), layout::R_ONE);
        assert_eq!(u("R_LEN"), layout::R_LEN);
        assert_eq!(u("TABLE_LEN"), layout::TABLE_LEN);
        assert_eq!(u("COLUMN_LEN"), layout::column_len(&m));
        assert_eq!(u("MODEL_STATES"), m.n_states());
        assert_eq!(u("MODE_RECORD") as u32, layout::MODE_RECORD);
        assert_eq!(u("MODE_SUBTRACT") as u32, layout::MODE_SUBTRACT);
        assert_eq!(u("STATUS_RUNNING") as u32, layout::STATUS_RUNNING);
        assert_eq!(u("STATUS_DIVERGED") as u32, layout::STATUS_DIVERGED);
        assert_eq!(u("STATUS_SKIP") as u32, layout::STATUS_SKIP);
        for (k, e) in m.events().iter().enumerate() {
            let code = u(&format!("STATUS_{}", e.status.name)) as u32;
            assert_eq!(code, layout::STATUS_EVENT + k as u32);
            assert_eq!(m.status_name(code), e.status.name);
        }
        for p in m.params() {
            let name = &p.name.name;
            assert_eq!(u(&format!("P_{name}")), m.param_index(name).unwrap());
        }
        for o in m.observables() {
            let name = &o.name.name;
            assert_eq!(u(&format!("OBS_{name}")), m.observable_index(name).unwrap());
        }
        match constant(&module, "MODEL_DIVERGENCE_BOUND") {
            naga::Literal::F64(v) => assert_eq!(v, m.divergence_bound()),
            l => panic!("MODEL_DIVERGENCE_BOUND: {l:?}"),
        }
        match constant(&module, "REAL_MAX") {
            naga::Literal::F64(v) => assert_eq!(v, f64::MAX),
            l => panic!("REAL_MAX: {l:?}"),
        }
    }
}
