//! The figure writer: decodable PNG and well-formed SVG with the expected names and content that
//! is not blank (pixel variance, every series' colour present, labels in the SVG text).

use erasure::output::plot::{Axis, Chart, Figure, Legend, ROW_HEIGHT, Series, size, write};

fn figure() -> Figure {
    let xs: Vec<f64> = (0..50).map(|i| 1e5 * 10f64.powf(i as f64 / 10.0)).collect();
    let top = Chart::new(
        "test: log-log with a band",
        Axis::log("M [M_sun]"),
        Axis::log("D_II [kpc^2 km^2 s^-2 / Gyr]"),
    )
    .with(
        Series::line("CDM", 0, xs.iter().map(|&x| (x, x.sqrt())).collect()).with_band(
            xs.iter()
                .map(|&x| (x, 0.8 * x.sqrt(), 1.25 * x.sqrt()))
                .collect(),
        ),
    )
    .with(Series::dashed(
        "WDM",
        1,
        xs.iter().map(|&x| (x, 0.5 * x.sqrt())).collect(),
    ))
    .with_horizontal(300.0, "bar age")
    .with_legend(Legend::LowerRight);
    let bottom = Chart::new(
        "test: linear",
        Axis::linear("t [Gyr]"),
        Axis::linear("fraction"),
    )
    .with(Series::points(
        "measured",
        2,
        (0..20)
            .map(|i| (i as f64, (i as f64 / 20.0).powi(2)))
            .collect(),
    ))
    .with_vertical(5.0, "");
    Figure {
        name: "fig_test".into(),
        note: "test figure".into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![top, bottom],
    }
}

#[test]
fn png_and_svg_are_written_decodable_and_not_blank() {
    let dir = tempfile::tempdir().unwrap();
    let fig = figure();
    write(&fig, dir.path()).unwrap();
    if let Ok(keep) = std::env::var("ERASURE_KEEP_TEST_FIGURES") {
        write(&fig, std::path::Path::new(&keep)).unwrap();
    }
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        vec!["fig_test.png", "fig_test.svg"],
        "no stray temp files"
    );

    let mut decoder =
        png::Decoder::new(std::fs::File::open(dir.path().join("fig_test.png")).unwrap());
    // indexed PNGs expanded to RGB
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), size(&fig));
    let px = &buf[..info.buffer_size()];
    let channels = info.color_type.samples();
    // not blank: the grey-level variance is far from zero
    let grey: Vec<f64> = px
        .chunks(channels)
        .map(|c| c[..3].iter().map(|&v| v as f64).sum::<f64>() / 3.0)
        .collect();
    let mean = grey.iter().sum::<f64>() / grey.len() as f64;
    let var = grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64;
    assert!(var > 100.0, "pixel variance {var}");
    // every series' colour (Okabe-Ito orange, sky blue, reddish purple) is drawn
    for rgb in [[230u8, 159, 0], [86, 180, 233], [204, 121, 167]] {
        let n = px.chunks(channels).filter(|c| c[..3] == rgb).count();
        assert!(n > 50, "colour {rgb:?} on {n} pixels");
    }

    let svg = std::fs::read_to_string(dir.path().join("fig_test.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    for want in [
        "M [M_sun]",
        "fraction",
        "CDM",
        "WDM",
        "bar age",
        "test figure",
    ] {
        assert!(texts.iter().any(|t| t.contains(want)), "SVG lacks {want:?}");
    }
    let lines = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") || n.has_tag_name("path"))
        .count();
    assert!(lines >= 4, "{lines} line elements");
}

#[test]
fn a_figure_without_data_is_an_error_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let empty = Figure {
        name: "fig_empty".into(),
        note: String::new(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![Chart::new("empty", Axis::linear("x"), Axis::log("y"))],
    };
    assert!(write(&empty, dir.path()).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
