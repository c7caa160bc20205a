//! Formation pictures: the trace, the GIF (decoded back) and the PNG.

use ferrobot_swarm::{
    FormationConfig, RenderOptions, Shape, SwarmError, formation_gif, formation_png, run_formation,
    run_formation_traced,
};

#[test]
fn the_trace_matches_the_plain_run_and_ends_complete() {
    let config = FormationConfig::new(Shape::Square, 9, 4);
    let (report, trace) = run_formation_traced(&config, 5).unwrap();
    assert_eq!(report, run_formation(&config).unwrap(), "recording must not change the run");
    let (first, last) = (&trace.frames[0], trace.frames.last().unwrap());
    assert_eq!(first.time_s, 0.0);
    assert_eq!(last.time_s, report.time_s);
    assert!(last.complete && !first.complete);
    assert_eq!(last.positions.len(), 9);
    // Every active follower sits within tolerance of its slot at the end; the leader has none.
    assert!(last.slots[0].is_none());
    for (p, s) in last.positions.iter().zip(&last.slots).skip(1) {
        let s = s.expect("a slot");
        assert!(((p.0 - s.0).powi(2) + (p.1 - s.1).powi(2)).sqrt() <= config.tolerance_m);
    }
}

#[test]
fn the_gif_decodes_to_the_requested_frames_and_is_deterministic() {
    let configs = [FormationConfig::new(Shape::Line, 5, 1), FormationConfig::new(Shape::Circle, 5, 1)];
    let traces: Vec<_> = configs.iter().map(|c| run_formation_traced(c, 2).unwrap().1).collect();
    let options = RenderOptions { size_px: 120, max_frames: 10, ..RenderOptions::default() };
    let refs: Vec<_> = traces.iter().collect();
    let bytes = formation_gif(&refs, &options).unwrap();
    assert_eq!(bytes, formation_gif(&refs, &options).unwrap(), "same runs, same bytes");
    let mut decoder = gif::DecodeOptions::new().read_info(bytes.as_slice()).unwrap();
    assert_eq!((decoder.width(), decoder.height()), (120, 120));
    let mut frames = 0;
    let mut holds = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        frames += 1;
        assert!(u32::from(frame.left) + u32::from(frame.width) <= 120);
        holds += usize::from(frame.delay == options.hold_cs);
    }
    assert_eq!(frames, 20, "ten per run");
    assert_eq!(holds, 2, "each run's last frame is held");
}

#[test]
fn the_png_is_a_png_and_bad_sizes_are_errors() {
    let (_, trace) = run_formation_traced(&FormationConfig::new(Shape::Triangle, 4, 2), 10).unwrap();
    let png = formation_png(&trace, usize::MAX, &RenderOptions::default()).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let tiny = RenderOptions { size_px: 8, ..RenderOptions::default() };
    assert!(matches!(formation_png(&trace, 0, &tiny), Err(SwarmError::Parameter { name: "size_px", .. })));
    assert!(matches!(formation_gif(&[], &RenderOptions::default()), Err(SwarmError::Parameter { name: "traces", .. })));
}
