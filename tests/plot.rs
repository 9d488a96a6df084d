//! The PNG plots exist, decode, have the expected pixel size and are not blank.

use hsm_engines::fast::FastEngine;
use hsm_jobs::sweep::compute_map;
use hsm_model::design::{Design, Problem, Var};
use hsm_plot as plot;
use std::path::Path;

/// Decode a PNG: (width, height, RGB(A) bytes, channels).
fn decode(path: &Path) -> (u32, u32, Vec<u8>, usize) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf, info.color_type.samples())
}

/// Check size and that a fair share of the pixels is not white.
fn check(path: &Path, size: (u32, u32)) {
    let (w, h, px, ch) = decode(path);
    assert_eq!((w, h), size, "{}", path.display());
    let coloured = px.chunks(ch).filter(|p| p[..3] != [255, 255, 255]).count();
    let share = coloured as f64 / (w * h) as f64;
    assert!(
        share > 0.02,
        "{}: only {share} of the pixels drawn",
        path.display()
    );
}

#[test]
fn map_and_overview_pngs() {
    let p = Problem::new(Design::paper_optimum());
    let e = FastEngine::new();
    let dir = tempfile::tempdir().unwrap();
    let pairs = [(Var::H, Var::Beta), (Var::H, Var::RB), (Var::Beta, Var::RB)];
    let maps: Vec<_> = pairs
        .iter()
        .map(|&(x, y)| compute_map(&e, &p, x, y, 10, 1000, &|_| {}).unwrap())
        .collect();
    let one = dir.path().join("map.png");
    plot::map_png(&one, &maps[0], &p).unwrap();
    check(&one, plot::MAP_SIZE);
    let all = dir.path().join("overview.png");
    plot::overview_png(&all, &maps, &p).unwrap();
    check(&all, plot::overview_size(3));
    assert_eq!(plot::overview_size_of(&maps), plot::overview_size(3));
    let single = dir.path().join("overview1.png");
    plot::overview_png(&single, &maps[..1], &p).unwrap();
    check(&single, plot::overview_size(2));
    // no temporary files are left beside the images
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| n.ends_with(".png")), "{names:?}");
}

#[test]
fn the_map_shows_the_colour_scale() {
    // a map whose cells are all feasible has no hatching: its pixels include viridis colours
    let p = Problem::new(Design::paper_optimum());
    let map = compute_map(&FastEngine::new(), &p, Var::H, Var::L, 6, 100, &|_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h-l.png");
    plot::map_png(&path, &map, &p).unwrap();
    let (_, _, px, ch) = decode(&path);
    let lo = plot::viridis(0.5 / 200.0);
    let hi = plot::viridis(199.5 / 200.0);
    let has = |c: plotters::style::RGBColor| px.chunks(ch).any(|p| p[..3] == [c.0, c.1, c.2]);
    assert!(has(lo) && has(hi), "the colour bar spans the scale");
}

#[test]
fn convergence_png() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("conv.png");
    let pts: Vec<(f64, f64)> = (1..60)
        .map(|k| (k as f64 * 24.0, 4e-8 * (1.0 + 100.0 / k as f64)))
        .collect();
    plot::convergence_png(&path, &pts, "CMA-ES, seed 1").unwrap();
    check(&path, plot::CONVERGENCE_SIZE);
    // degenerate input still draws axes
    let empty = dir.path().join("empty.png");
    plot::convergence_png(&empty, &[(0.0, f64::INFINITY)], "nothing feasible yet").unwrap();
    check(&empty, plot::CONVERGENCE_SIZE);
    let flat = dir.path().join("flat.png");
    plot::convergence_png(&flat, &[(10.0, 1e-7), (20.0, 1e-7)], "flat").unwrap();
    check(&flat, plot::CONVERGENCE_SIZE);
}

#[test]
fn designs_png() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("designs.png");
    let designs = [
        ("initial", Design::paper_initial()),
        ("optimum", Design::paper_optimum()),
    ];
    plot::designs_png(&path, &designs).unwrap();
    check(&path, plot::designs_size(2));
    // a design whose links cannot reach the region is drawn too (rails only)
    let mut short = Design::paper_initial();
    short.l = 50.0;
    let path = dir.path().join("short.png");
    plot::designs_png(&path, &[("short links", short)]).unwrap();
    check(&path, plot::designs_size(1));
}

#[test]
fn maps_without_feasible_or_finite_cells_still_draw() {
    use hsm_jobs::sweep::{Cell, MapResult};
    let p = Problem::new(Design::paper_optimum());
    let dir = tempfile::tempdir().unwrap();
    let n = 5;
    let levels: Vec<f64> = (0..n).map(|k| k as f64).collect();
    for (name, cell) in [
        (
            "undefined.png",
            Cell {
                geaf: f64::INFINITY,
                violations: 1,
                first: 0,
            },
        ),
        (
            "spacing.png",
            Cell {
                geaf: 1e-7,
                violations: 1 << 2,
                first: 2,
            },
        ),
    ] {
        let map = MapResult {
            x: Var::Psi,
            y: Var::Alpha,
            xs: levels.clone(),
            ys: levels.clone(),
            cells: vec![cell; n * n],
        };
        assert!(map.best().is_none());
        let path = dir.path().join(name);
        plot::map_png(&path, &map, &p).unwrap();
        check(&path, plot::MAP_SIZE);
        plot::overview_png(&path, &[map], &p).unwrap();
        check(&path, plot::overview_size(2));
    }
}

#[test]
fn the_sweep_draws_through_the_png_renderer_and_reports_its_errors() {
    use hsm_jobs::sweep::{run_maps, MapRenderer, MapsOptions, NoPlots, SweepError};
    use hsm_plot::{PlotError, PngMaps};
    let p = Problem::new(Design::paper_optimum());
    let e = FastEngine::new();
    let opts = MapsOptions {
        grid: 4,
        pairs: vec![(Var::H, Var::Beta)],
        chunk: 100,
        resume: false,
    };
    assert!(PngMaps.draws() && !NoPlots.draws());
    let dir = tempfile::tempdir().unwrap();
    let r = run_maps(&e, &p, dir.path(), &opts, &PngMaps, &|_| {}).unwrap();
    assert_eq!(r.summary.maps[0].png.as_deref(), Some("h-beta.png"));
    assert_eq!(r.summary.overview.as_deref(), Some("overview.png"));
    check(&dir.path().join("h-beta.png"), plot::MAP_SIZE);
    check(&dir.path().join("overview.png"), plot::overview_size(2));
    // without plots: no images, and the summaries name none
    let bare = tempfile::tempdir().unwrap();
    let r = run_maps(&e, &p, bare.path(), &opts, &NoPlots, &|_| {}).unwrap();
    assert_eq!(r.summary.maps[0].png, None);
    assert_eq!(r.summary.overview, None);
    assert!(!bare.path().join("h-beta.png").exists());
    assert!(!bare.path().join("overview.png").exists());
    // an image that cannot be written: the plot's own error, inside the sweep's
    let blocked = tempfile::tempdir().unwrap();
    std::fs::create_dir(blocked.path().join("h-beta.png")).unwrap();
    let err = run_maps(&e, &p, blocked.path(), &opts, &PngMaps, &|_| {}).unwrap_err();
    let SweepError::Render(render) = &err else {
        panic!("expected a render error, got {err:?}");
    };
    let plot_err = render.downcast_ref::<PlotError>().expect("a PlotError");
    assert!(matches!(plot_err, PlotError::Write { .. }), "{plot_err:?}");
    let path = blocked.path().join("h-beta.png");
    assert_eq!(err.to_string(), path.display().to_string());
    assert!(std::error::Error::source(&err).is_some());
}

#[test]
fn shared_and_per_map_colour_ranges() {
    use hsm_jobs::sweep::{run_maps, MapsOptions};
    use hsm_plot::{ColourScale, PngMapsWith};
    let p = Problem::new(Design::paper_optimum());
    let e = FastEngine::new();
    let opts = MapsOptions {
        grid: 6,
        pairs: vec![(Var::H, Var::Beta), (Var::L, Var::RB)],
        chunk: 100,
        resume: false,
    };
    let shared = tempfile::tempdir().unwrap();
    run_maps(
        &e,
        &p,
        shared.path(),
        &opts,
        &PngMapsWith(ColourScale::Shared),
        &|_| {},
    )
    .unwrap();
    let per_map = tempfile::tempdir().unwrap();
    run_maps(
        &e,
        &p,
        per_map.path(),
        &opts,
        &PngMapsWith(ColourScale::PerMap),
        &|_| {},
    )
    .unwrap();
    for name in ["h-beta.png", "l-r_b.png", "overview.png"] {
        check(
            &shared.path().join(name),
            decode_size(&per_map.path().join(name)),
        );
    }
    // On the shared range a map is drawn again once every map is known: its image differs from
    // the one on its own range (the other map spans more).
    let a = decode(&shared.path().join("h-beta.png")).2;
    let b = decode(&per_map.path().join("h-beta.png")).2;
    assert_ne!(a, b, "the shared range redraws the maps");
}

fn decode_size(path: &Path) -> (u32, u32) {
    let (w, h, _, _) = decode(path);
    (w, h)
}

#[test]
fn convergence_with_restarts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("conv.png");
    let pts: Vec<(f64, f64)> = (1..200)
        .map(|k| (k as f64 * 24.0, 2e-8 * (1.0 + 300.0 / k as f64)))
        .collect();
    plot::convergence_restarts_png(&path, &pts, &[1200.0, 3000.0], "restarts").unwrap();
    check(&path, plot::CONVERGENCE_SIZE);
}
