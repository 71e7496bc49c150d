fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(10000);
    let text = nbh_compiler::synth::program(n);
    let t = std::time::Instant::now();
    let (ast, d) = nbh_compiler::parse::parse_file(nbh_compiler::span::FileId(0), &text);
    eprintln!("parse {:?} items {} diags {}", t.elapsed(), ast.items.len(), d.len());
    let t = std::time::Instant::now();
    let mut diags = nbh_compiler::diagnostics::Diagnostics::new();
    let _hir = nbh_compiler::check::check(&[ast], &mut diags);
    eprintln!("check {:?} diags {}", t.elapsed(), diags.len());
}
