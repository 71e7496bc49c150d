//! Robustness: random bytes and randomly mutated valid programs never panic or hang the
//! compiler, and always end in diagnostics or success; every diagnostic renders (its spans lie
//! inside its file).
//!
//! `cargo test` runs a few thousand cases; the ignored `robustness_long` runs 100,000 (CI runs
//! it with `cargo test -p nbh-compiler --test robustness -- --ignored`). Seeds are fixed, so a
//! failure reproduces; set `NBH_FUZZ_SEED` to explore other inputs.

use nbh_compiler::diagnostics::{Color, render_human, render_json};

/// splitmix64: small, fast, deterministic.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }
}

const TOKENS: &[&str] = &[
    "agent",
    "layer",
    "period",
    "12 ms",
    "part",
    "input",
    "mirror",
    "sensor",
    "actuator",
    "behavior",
    "activation",
    "priority",
    "inhibit",
    "by",
    "follows",
    "extern",
    "fn",
    "component",
    "struct",
    "enum",
    "use",
    "program",
    "root",
    "hardware",
    "in",
    "out",
    "let",
    "if",
    "else",
    "init",
    "tau",
    "hold",
    "prev(",
    "mean(",
    "any(",
    "sum(",
    "argmin(",
    "count(",
    "m in ",
    "in 0..4",
    "where",
    "..",
    "w[i]",
    "[4]",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ";",
    ",",
    ":",
    "::",
    ".",
    "<-",
    "->",
    ">",
    "<",
    "=",
    "==",
    "+",
    "-",
    "*",
    "/",
    "!",
    "&&",
    "||",
    "x",
    "A",
    "0",
    "1.5",
    "true",
    "\"s\"",
    "//c\n",
    "/*",
    "*/",
    "\n",
    " ",
    "é",
    "\u{0}",
    "9999999999999999999999",
];

fn seeds() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ui/valid");
    let mut out: Vec<String> = std::fs::read_dir(dir)
        .expect("tests/ui/valid exists")
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "nbh"))
        .map(|e| std::fs::read_to_string(e.path()).expect("readable"))
        .collect();
    out.sort();
    out
}

fn char_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut s = text.to_string();
    for _ in 0..1 + rng.below(4) {
        let a = char_boundary(&s, rng.below(s.len() + 1));
        let b = char_boundary(&s, a + rng.below(40));
        match rng.below(5) {
            0 => s.replace_range(a..b, ""),
            1 => {
                let piece = s[a..b].to_string();
                let at = char_boundary(&s, rng.below(s.len() + 1));
                s.insert_str(at, &piece);
            }
            2 => s.insert_str(a, TOKENS[rng.below(TOKENS.len())]),
            3 => s.replace_range(a..b, TOKENS[rng.below(TOKENS.len())]),
            _ => {
                let c = char::from(b' ' + rng.below(95) as u8);
                s.insert(a, c);
            }
        }
    }
    s
}

fn random_text(rng: &mut Rng) -> String {
    let len = rng.below(600);
    if rng.below(2) == 0 {
        let bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        String::from_utf8_lossy(&bytes).into_owned()
    } else {
        (0..len / 4).map(|_| TOKENS[rng.below(TOKENS.len())]).collect::<Vec<_>>().join(" ")
    }
}

fn check_one(text: &str) {
    let checked = nbh_compiler::check_sources(&[("fuzz.nbh", text)]);
    // Rendering touches every span: an out-of-range span would show up here.
    let human = render_human(&checked.sources, &checked.diagnostics, Color::Never);
    let json = render_json(&checked.sources, &checked.diagnostics);
    assert!(!human.contains("could not show source"), "bad span for input:\n{text}\n{human}");
    assert_eq!(json.lines().count(), checked.diagnostics.len());
    // What checks clean goes through the rest of the pipeline: code generation and graphs.
    if !checked.has_errors() {
        let code = nbh_compiler::codegen::generate(&checked.hir, &["fuzz.nbh".to_string()]);
        assert!(code.is_ok(), "codegen failed on a clean program: {:?}\n{text}", code.err());
        let programs = checked.hir.programs.len();
        let pick = checked.hir.programs.first().map(|p| p.name.clone());
        let graph = nbh_compiler::graph::Graph::select(
            &checked.hir,
            &checked.sources,
            if programs > 1 { pick.as_deref() } else { None },
        );
        if let Ok(g) = graph {
            let _ = nbh_compiler::graph::dot::render(&g);
            let _ = nbh_compiler::graph::svg::render(&nbh_compiler::graph::layout::layout(&g));
        }
    }
}

fn run(cases: usize, seed: u64) {
    let seed = std::env::var("NBH_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(seed);
    let mut rng = Rng(seed);
    let seeds = seeds();
    for i in 0..cases {
        let pick = rng.below(seeds.len());
        let text = if i % 3 == 0 { random_text(&mut rng) } else { mutate(&mut rng, &seeds[pick]) };
        let result = std::panic::catch_unwind(|| check_one(&text));
        if result.is_err() {
            panic!("case {i} (seed {seed}) panicked on input:\n{text}");
        }
    }
}

#[test]
fn random_and_mutated_inputs_never_panic() {
    run(3_000, 1);
}

#[test]
#[ignore = "long: 100,000 cases; CI runs it"]
fn robustness_long() {
    run(100_000, 2);
}

#[test]
fn pathological_inputs() {
    let deep_parens =
        format!("agent A {{ layer l period 12 ms {{ sensor x = {}1{}; }} }}", "(".repeat(100_000), ")".repeat(100_000));
    let deep_braces = "{".repeat(100_000);
    let long_chain = format!("agent A {{ layer l period 12 ms {{ sensor x = 1{}; }} }}", " + 1".repeat(50_000));
    let prefix_run = format!("agent A {{ layer l period 12 ms {{ sensor x = {}1; }} }}", "- ".repeat(50_000));
    let not_run = format!("agent A {{ layer l period 12 ms {{ sensor x = {}true; }} }}", "!".repeat(50_000));
    let else_chain = format!(
        "agent A {{ layer l period 12 ms {{ sensor x = if true {{ 1 }}{} else {{ 2 }}; }} }}",
        " else if true { 1 }".repeat(20_000)
    );
    let many_items = "enum E { A }\n".repeat(20_000);
    // Reductions nested 150 deep, each of 256 elements: unrolled up to the layer's budget only.
    let nested_reductions = format!(
        "agent A {{ layer l period 12 ms {{ sensor x = {}true{}; }} }}",
        "any(k in 0..256: ".repeat(150),
        ")".repeat(150)
    );
    let big_arrays = "agent A { layer l period 12 ms { sensor w[256] = sum(k in 0..256: k + i); sensor v[m in w] = any(k in 0..256: m > k); } }".to_string();
    for text in [
        deep_parens,
        deep_braces,
        long_chain,
        prefix_run,
        not_run,
        else_chain,
        many_items,
        nested_reductions,
        big_arrays,
        String::new(),
        "\u{feff}".into(),
    ] {
        check_one(&text);
    }
}
