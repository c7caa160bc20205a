//! IoU, precision/recall and mAP@0.5 on hand-made cases with known answers.

use ferrobot_perception::*;

fn b(x0: f64, y0: f64, x1: f64, y1: f64) -> BoundingBox {
    BoundingBox { x_min: x0, y_min: y0, x_max: x1, y_max: y1 }
}

fn lb(class: ObjectClass, bbox: BoundingBox, score: f64) -> LabeledBox {
    LabeledBox { class, bbox, score }
}

#[test]
fn iou_known_values() {
    let a = b(0.0, 0.0, 2.0, 2.0);
    assert_eq!(a.iou(&a), 1.0);
    assert_eq!(a.iou(&b(1.0, 0.0, 3.0, 2.0)), 2.0 / 6.0);
    assert_eq!(a.iou(&b(5.0, 5.0, 6.0, 6.0)), 0.0);
}

#[test]
fn perfect_detections_score_one() {
    let truth = vec![vec![
        lb(ObjectClass::Ball, b(0.0, 0.0, 10.0, 10.0), 1.0),
        lb(ObjectClass::Cube, b(20.0, 0.0, 30.0, 10.0), 1.0),
    ]];
    let r = evaluate(&truth, &truth, 0.5);
    assert_eq!((r.precision, r.recall, r.map, r.class_accuracy), (1.0, 1.0, 1.0, 1.0));
}

#[test]
fn known_precision_recall_and_ap() {
    use ObjectClass::*;
    // Two balls in the truth. Predictions by score: hit (0.9), false positive (0.8), hit (0.7),
    // and a cube where a ball is (a wrong class). Ball AP with all-point interpolation:
    // recall 0.5 at precision 1, recall 1 at precision 2/3 → 0.5·1 + 0.5·2/3.
    let truth = vec![vec![lb(Ball, b(0.0, 0.0, 10.0, 10.0), 1.0), lb(Ball, b(20.0, 0.0, 30.0, 10.0), 1.0)]];
    let pred = vec![vec![
        lb(Ball, b(0.0, 0.0, 10.0, 10.0), 0.9),
        lb(Ball, b(50.0, 50.0, 60.0, 60.0), 0.8),
        lb(Ball, b(21.0, 0.0, 30.0, 10.0), 0.7),
        lb(Cube, b(0.0, 0.0, 10.0, 10.0), 0.6),
    ]];
    let r = evaluate(&pred, &truth, 0.5);
    assert_eq!(r.true_positives, 2);
    assert_eq!(r.precision, 0.5);
    assert_eq!(r.recall, 1.0);
    assert!((r.ap_per_class["ball"] - (0.5 + 0.5 * 2.0 / 3.0)).abs() < 1e-12);
    assert_eq!(r.map, r.ap_per_class["ball"]); // cubes are not in the truth: not averaged
    assert_eq!(r.class_accuracy, 1.0);
    // A duplicate of a matched box is a false positive, not a second hit.
    let dup = vec![vec![lb(Ball, b(0.0, 0.0, 10.0, 10.0), 0.9), lb(Ball, b(0.0, 0.0, 10.0, 10.0), 0.8)]];
    let r = evaluate(&dup, &truth, 0.5);
    assert_eq!((r.true_positives, r.precision, r.recall), (1, 0.5, 0.5));
}
