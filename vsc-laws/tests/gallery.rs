//! The catalogue's gallery (`examples/gallery`): its table as a snapshot,
//! and the facts each row must show whatever its digits.

#[path = "../examples/gallery/table.rs"]
#[allow(dead_code)]
mod table;

use table::{fly_all, render, Row};

fn row<'a>(rows: &'a [Row], prefix: &str) -> &'a Row {
    rows.iter()
        .find(|r| r.name.starts_with(prefix))
        .expect("a gallery row")
}

#[test]
fn the_gallery_table_is_the_snapshot_and_each_row_shows_its_manifolds_property() {
    let rows = fly_all();
    // The unmatched f1 = 0.2: a static manifold keeps x1 = f1 / lambda = 0.1
    // (plus the layer's share), the dynamic one integrates it away, the
    // integral manifold keeps its nominal loop's f1 k2 / k1 = 0.2.
    let csm = row(&rows, "conventional, sigma");
    assert!((csm.steady - 0.1).abs() < 0.005, "{}", csm.steady);
    let dsm = row(&rows, "dynamic");
    assert!(dsm.steady < csm.steady / 100.0, "{}", dsm.steady);
    let integral = row(&rows, "integral");
    assert_eq!(integral.reaching, 0.0, "sigma(0) = 0: no reaching phase");
    assert!((integral.steady - 0.2).abs() < 0.01, "{}", integral.steady);
    // The terminal forms pull x1 closer than the linear manifold does:
    // on their manifold (f1 / beta)^(1/gamma) = 0.01, not 0.1.
    for prefix in ["terminal", "fast terminal"] {
        let t = row(&rows, prefix);
        assert!(t.steady < csm.steady / 3.0, "{prefix}: {}", t.steady);
    }
    // Gao's law switches at every step (its quasi-sliding mode): a
    // chattering command, where the boundary-layer rows are smooth.
    let gao = row(&rows, "sampled");
    assert!(gao.tv_u > 1000.0 * csm.tv_u, "{} vs {}", gao.tv_u, csm.tv_u);
    // Margins where the loop is linear at its end: the layer's crossover
    // rho / eps = 200 rad/s gives a delay margin near (pi/2) / 200 = 7.9 ms.
    for r in [csm, dsm, integral] {
        let dm = *r.delay_margin.as_ref().expect("a delay margin");
        assert!((dm - 7.85).abs() < 0.5, "{}: {dm} ms", r.name);
    }
    assert!(
        row(&rows, "terminal").delay_margin.is_err(),
        "saturated at its end"
    );
    let text = render(&rows);
    // The committed copy (figures/gallery.md, written by `cargo xtask
    // reproduce-figures`) is what the code produces.
    let committed = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../figures/gallery.md"))
        .expect("figures/gallery.md");
    assert_eq!(
        committed, text,
        "figures/gallery.md is stale: run cargo xtask reproduce-figures"
    );
    insta::assert_snapshot!(text);
}
