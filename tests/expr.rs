//! The expression language: parser and error positions, symbolic derivatives, the register
//! tape (scalar and lanes) and its simplifications.

use crate::common::Rng;
use maglev_bif::expr::{parse, Graph, Id, Tape};

const VARS: [&str; 3] = ["x", "y", "p"];

/// A random smooth-almost-everywhere expression in x, y, p (every function is applied to
/// an argument inside its domain).
fn random_expr(r: &mut Rng, depth: u32) -> String {
    if depth == 0 || r.below(5) == 0 {
        return match r.below(3) {
            0 => format!("({:.3})", r.uniform(-2.0, 2.0)),
            _ => VARS[r.below(3) as usize].to_string(),
        };
    }
    let a = random_expr(r, depth - 1);
    let b = random_expr(r, depth - 1);
    match r.below(17) {
        0 => format!("({a} + {b})"),
        1 => format!("({a} - {b})"),
        2 | 3 => format!("({a} * {b})"),
        4 => format!("({a} / (1.5 + ({b})^2))"),
        5 => format!("(({a})^{})", r.below(5)),
        6 => format!("(({a})^2 + 0.5)^{:.2}", r.uniform(-1.5, 2.5)),
        7 => format!("sqrt({a}^2 + 1)"),
        8 => format!("abs({a})"),
        9 => format!("min({a}, {b})"),
        10 => format!("max({a}, {b})"),
        11 => format!("sin({a})"),
        12 => format!("cos({a})"),
        13 => format!("exp(tanh({a}))"),
        14 => format!("log(({a})^2 + 0.25)"),
        15 => format!("tanh({a})"),
        _ => format!("if({a} > {b} || !({a} < -1), {a}, -{b})"),
    }
}

/// Builds `text` into `g` with x, y, p as input slots 0, 1, 2.
fn build(g: &mut Graph, text: &str) -> Id {
    let ast = parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    let ids: Vec<Id> = (0..3).map(|k| g.input(k)).collect();
    g.lower(text, &ast, false, &mut |name, span| {
        let k = VARS.iter().position(|v| *v == name);
        Ok(ids[k.unwrap_or_else(|| panic!("{name} at {span:?}"))])
    })
    .unwrap_or_else(|e| panic!("{text}: {e}"))
}

/// Oracle: hand-parenthesised readings of the grammar (precedence, associativity, unary
/// minus below `^`), checked through the fully parenthesised display.
#[test]
fn parser_follows_precedence_and_associativity() {
    let cases = [
        ("-x^2", "(-(x ^ 2.0))"),
        ("2^-1", "(2.0 ^ (-1.0))"),
        ("a-b-c", "((a - b) - c)"),
        ("a/b*c", "((a / b) * c)"),
        ("a+b*c^2", "(a + (b * (c ^ 2.0)))"),
        ("x^y^2", "(x ^ (y ^ 2.0))"),
        (
            "!a < b && c >= 1 || d == e",
            "(((!(a < b)) && (c >= 1.0)) || (d == e))",
        ),
        (
            "if(x > 0, min(x, 1), max(-x, abs(y)))",
            "if((x > 0.0), min(x, 1.0), max((-x), abs(y)))",
        ),
        ("1.5e-3 * .5", "(0.0015 * 0.5)"),
    ];
    for (text, want) in cases {
        let ast = parse(text).unwrap();
        assert_eq!(ast.to_string(), want, "{text}");
        assert_eq!(parse(&ast.to_string()).unwrap().to_string(), want);
    }
}

/// Oracle: the byte positions of the offending symbols, counted by hand.
#[test]
fn syntax_errors_name_the_symbol_and_its_position() {
    let cases = [
        ("a + sinh(x)", 4..8, "sinh", "unknown function"),
        ("1 + sin(x, y)", 4..7, "sin", "takes 1 argument, found 2"),
        ("max(x)", 0..3, "max", "takes 2 arguments, found 1"),
        ("if(x > 0, 1)", 0..2, "if", "takes 3 arguments"),
        ("2 * (x + 1", 4..5, "(", "never closed"),
        ("x + 1)", 5..6, ")", "without a matching"),
        ("x + * y", 4..5, "*", "unexpected '*'"),
        ("x +", 3..3, "", "ends where"),
        ("x = 1", 2..3, "=", "'=='"),
        ("x $ 1", 2..3, "$", "unexpected character"),
        ("a < b < c", 6..7, "<", "do not chain"),
        ("1.2.3", 0..5, "1.2.3", "malformed number"),
    ];
    for (text, span, symbol, msg) in cases {
        let e = parse(text).unwrap_err();
        assert_eq!(e.span, span, "{text}: {e}");
        assert_eq!(e.symbol, symbol, "{text}");
        assert!(e.message.contains(msg), "{text}: {}", e.message);
    }
}

/// Oracle: a number where a condition belongs (and the reverse) is refused at its span.
#[test]
fn conditions_and_numbers_do_not_mix() {
    let mut g = Graph::new();
    for (text, span) in [
        ("if(x, 1, 2)", 3..4),
        ("x + (y > 1)", 4..11),
        ("x && y > 0", 0..1),
    ] {
        let ast = parse(text).unwrap();
        let x = g.input(0);
        let e = g
            .lower(text, &ast, false, &mut |_, _| Ok(x))
            .map(|_| ())
            .unwrap_err();
        assert_eq!(e.span, span, "{text}: {e}");
    }
}

/// Oracle: central differences of the direct evaluation, for 300 random expressions at
/// random points (points within 1e-4 of a kink of abs/min/max/if are skipped by comparing
/// two step sizes).
#[test]
fn symbolic_derivatives_match_central_differences() {
    let mut r = Rng(7);
    let mut checked = 0;
    for _ in 0..300 {
        let text = random_expr(&mut r, 4);
        let mut g = Graph::new();
        let f = build(&mut g, &text);
        let dfdx = g.diff(f, 0);
        let dfdy = g.diff(f, 1);
        for _ in 0..3 {
            let pt = [
                r.uniform(-1.5, 1.5),
                r.uniform(-1.5, 1.5),
                r.uniform(-1.5, 1.5),
            ];
            for (k, d) in [(0usize, dfdx), (1, dfdy)] {
                let fd = |h: f64| {
                    let (mut a, mut b) = (pt, pt);
                    a[k] += h;
                    b[k] -= h;
                    (g.eval(f, &a) - g.eval(f, &b)) / (2.0 * h)
                };
                let (f1, f2) = (fd(1e-5), fd(2e-5));
                if (f1 - f2).abs() > 1e-6 * (1.0 + f1.abs()) {
                    continue; // a kink between the samples
                }
                let exact = g.eval(d, &pt);
                assert!(
                    (exact - f1).abs() <= 1e-6 * (1.0 + f1.abs()),
                    "d/d{} of {text} at {pt:?}: {exact} vs {f1}",
                    VARS[k]
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1200, "only {checked} smooth points");
}

/// Oracle: the direct evaluation of the parsed tree (`Ast::eval`, no graph, no tape) for
/// the tape's scalar run; the scalar run for the 8-lane run (bit for bit). 200 random
/// output pairs with p as a per-instance input.
#[test]
fn tape_scalar_equals_lanes_equals_the_tree() {
    let mut r = Rng(11);
    for _ in 0..200 {
        let texts = [random_expr(&mut r, 4), random_expr(&mut r, 4)];
        let mut g = Graph::new();
        let outs: Vec<Id> = texts.iter().map(|t| build(&mut g, t)).collect();
        let tape = Tape::compile(&g, 3, &|k| k != 2, &[vec![outs[0]], vec![outs[1], outs[0]]]);
        const L: usize = 8;
        let p = r.uniform(-1.5, 1.5);
        let pts: Vec<[f64; 2]> = (0..L)
            .map(|_| [r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5)])
            .collect();
        let mut lanes = tape.register_file::<[f64; L]>();
        lanes[2] = [p; L];
        tape.run_prelude(&mut lanes);
        for (l, pt) in pts.iter().enumerate() {
            lanes[0][l] = pt[0];
            lanes[1][l] = pt[1];
        }
        tape.run(1, &mut lanes);
        let mut regs = tape.register_file::<f64>();
        regs[2] = p;
        tape.run_prelude(&mut regs);
        for (l, pt) in pts.iter().enumerate() {
            regs[0] = pt[0];
            regs[1] = pt[1];
            tape.run(1, &mut regs);
            for (j, &o) in tape.groups[1].outputs.iter().enumerate() {
                let text = &texts[1 - j];
                let tree = parse(text).unwrap().eval(&|n| match n {
                    "x" => pt[0],
                    "y" => pt[1],
                    _ => p,
                });
                let got = regs[o as usize];
                assert_eq!(got.to_bits(), lanes[o as usize][l].to_bits(), "{text}");
                let close = (got - tree).abs() <= 1e-12 * (1.0 + tree.abs())
                    || (got.is_nan() && tree.is_nan());
                assert!(
                    close,
                    "{text} at {pt:?}, p = {p}: tape {got} vs tree {tree}"
                );
            }
        }
    }
}

/// Oracle: instruction counts worked out by hand.
#[test]
fn simplification_cse_and_hoisting_keep_tapes_small() {
    let mut g = Graph::new();
    let one = |g: &mut Graph, t: &str| build(g, t);
    // x*0, x*1, x+0, constant folding.
    let a = one(&mut g, "x*0 + y*1 + 0 + (2*3 + 1)*p^0");
    let zero = one(&mut g, "x*0");
    assert_eq!(g.constant(zero), Some(0.0));
    let b = one(&mut g, "y + 7");
    assert_eq!(a, b, "both are the node y + 7");
    // Shared subexpressions are one node; integer powers are multiplications.
    let s = one(&mut g, "sin(x)*sin(x) + x^3");
    let t = Tape::compile(&g, 3, &|k| k != 2, &[vec![s]]);
    // sin, sin*sin, x*x, x*x*x, sum
    assert_eq!(t.groups[0].body.len(), 5, "{:?}", t.groups[0].body);
    // Parameter-only work is hoisted: p*p and exp(p) go to the prelude.
    let h = one(&mut g, "exp(p) * x + p*p");
    let t = Tape::compile(&g, 3, &|k| k != 2, &[vec![h]]);
    assert_eq!(t.prelude.len(), 2);
    assert_eq!(t.groups[0].body.len(), 2);
    // d/dx x^3 stays small: (x + x) x + x x, four instructions.
    let c = one(&mut g, "x^3");
    let d = g.diff(c, 0);
    let t = Tape::compile(&g, 3, &|_| true, &[vec![d]]);
    assert!(t.len() <= 4, "{:?}", t.groups[0].body);
}
