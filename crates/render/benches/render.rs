//! The shelf scene of issue 21 rendered at 320×240 from the overhead and the wrist camera, one
//! frame per iteration into reused buffers (`cargo bench -p ferrobot-render`).

use criterion::{Criterion, criterion_group, criterion_main};
use ferrobot_render::{Renderer, RgbdImage, shelf_scene};

fn render(c: &mut Criterion) {
    let bench = shelf_scene(320, 240).expect("the shelf scene builds");
    let mut renderer = Renderer::new();
    for (name, camera) in &bench.cameras {
        let mut image = RgbdImage::blank(camera.clone()).expect("a valid camera");
        c.bench_function(&format!("render 320x240 rgbd {name}"), |b| {
            b.iter(|| renderer.render_into(&bench.scene, camera, &mut image).expect("renders"));
        });
    }
}

criterion_group!(benches, render);
criterion_main!(benches);
