//! The ordering node as a step function: one `(now_us, msg)` at a time, the latest window,
//! pose and victims kept, an order emitted when it changed, reached victims left out, and
//! matrices computed only when the core calls for one.

mod support;

use glide_messages::{Point2, Pose2};
use glide_ordering::node::{OrderUpdate, OrderingMsg, OrderingNode};
use glide_ordering::OrderingConfig;
use glide_params::UgvParams;
use support::{script, victims, Window, GEOMETRY, S, VEHICLE};

fn node() -> OrderingNode {
    OrderingNode::new(OrderingConfig::default(), &UgvParams::default())
}

fn step(n: &mut OrderingNode, now_us: u64, msg: OrderingMsg) -> Vec<OrderUpdate> {
    let mut out = Vec::new();
    n.handle(now_us, msg, &mut |u| out.push(u));
    out
}

/// A node with its first order: victims, then the map, then the pose that completes them.
fn started(w: &mut Window) -> (OrderingNode, OrderUpdate) {
    let mut n = node();
    assert!(step(&mut n, 0, OrderingMsg::Victims(victims())).is_empty(), "no map yet");
    assert!(step(&mut n, 0, w.all()).is_empty(), "no pose yet");
    assert_eq!(n.recomputations(), 0);
    let mut out = step(&mut n, 0, OrderingMsg::Pose(VEHICLE));
    assert_eq!(out.len(), 1, "victims, map and pose give the first order");
    assert_eq!(n.recomputations(), 1);
    (n, out.pop().unwrap())
}

/// The window cell in the middle of leg `k` of the current order.
fn middle_of_leg(n: &OrderingNode, k: usize) -> (u32, u32) {
    let leg = &n.ordering().legs()[k];
    GEOMETRY.cell_of(leg[leg.len() / 2]).unwrap()
}

#[test]
fn victims_map_and_pose_emit_an_order() {
    let mut w = Window::new();
    let (n, first) = started(&mut w);
    assert_eq!(first.victims, victims());
    assert_eq!(first.order.sequence.len(), 2);
    assert_eq!(Some(&first.order), n.ordering().order());
    assert_eq!(first.first_victim(), Some(victims()[first.order.sequence[0]]));
    assert_eq!(first.second_victim(), Some(victims()[first.order.sequence[1]]));
    assert!(n.reached().is_empty());
}

#[test]
fn an_arrived_victim_leaves_the_next_order() {
    let mut w = Window::new();
    let (mut n, first) = started(&mut w);
    let target = first.first_victim().unwrap();
    let other = first.second_victim().unwrap();

    // An arrival far from every victim reaches none.
    assert!(step(&mut n, S, OrderingMsg::Arrived { goal: Point2::new(30.0, 70.0), max_m: 1.0 }).is_empty());
    assert!(n.reached().is_empty());

    let out = step(&mut n, S, OrderingMsg::Arrived { goal: Point2::new(target.x + 0.3, target.y), max_m: 1.0 });
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].victims, vec![other]);
    assert_eq!(out[0].first_victim(), Some(other));
    assert_eq!(out[0].second_victim(), None);
    assert_eq!(n.reached(), &[target]);

    // The full list again, with the reached victim refined a little: it stays reached.
    let refined: Vec<Point2> =
        victims().into_iter().map(|v| if v == target { Point2::new(v.x + 0.4, v.y - 0.3) } else { v }).collect();
    assert!(step(&mut n, 2 * S, OrderingMsg::Victims(refined)).is_empty(), "nothing changed");
    assert_eq!(n.ordering().victims(), &[other]);
}

#[test]
fn a_map_change_away_from_every_leg_emits_nothing_and_costs_no_matrix() {
    let mut w = Window::new();
    let (mut n, _) = started(&mut w);
    // The window's far corner, well away from both legs.
    for (k, cell) in [(118, 78), (117, 78), (0, 79)].into_iter().enumerate() {
        let out = step(&mut n, (k as u64 + 1) * 3 * S, w.occupy(&[cell]));
        assert!(out.is_empty());
        assert_eq!(n.recomputations(), 1, "no matrix for {cell:?}");
        assert!(!n.ordering().map_recompute_pending());
    }
    // A new obstacle on a leg does cost one.
    let on_leg = middle_of_leg(&n, 0);
    step(&mut n, 20 * S, w.occupy(&[on_leg]));
    assert_eq!(n.recomputations(), 2);
}

#[test]
fn a_pose_alone_does_not_recompute() {
    let mut w = Window::new();
    let (mut n, _) = started(&mut w);
    for k in 1..=20u32 {
        let p = Pose2::new(VEHICLE.x - f64::from(k), VEHICLE.y - 0.5 * f64::from(k), 1.0);
        assert!(step(&mut n, u64::from(k) * S, OrderingMsg::Pose(p)).is_empty());
    }
    assert_eq!(n.recomputations(), 1);
}

#[test]
fn a_pose_serves_a_map_recompute_waiting_for_its_interval() {
    let mut w = Window::new();
    let (mut n, _) = started(&mut w);
    // A new obstacle on a leg at 1 s recomputes at once (no map recompute before).
    let on_leg = middle_of_leg(&n, 0);
    step(&mut n, S, w.occupy(&[on_leg]));
    assert_eq!(n.recomputations(), 2);
    // Another one half a second later waits for `min_recompute_s` (2 s) to pass.
    let on_leg = middle_of_leg(&n, 0);
    step(&mut n, S + S / 2, w.occupy(&[on_leg]));
    assert_eq!(n.recomputations(), 2);
    assert!(n.ordering().map_recompute_pending());
    // A pose inside the interval finds it still waiting; the first pose after it serves it.
    step(&mut n, 2 * S, OrderingMsg::Pose(VEHICLE));
    assert_eq!(n.recomputations(), 2);
    assert!(n.ordering().map_recompute_pending());
    step(&mut n, 3 * S, OrderingMsg::Pose(VEHICLE));
    assert_eq!(n.recomputations(), 3);
    assert!(!n.ordering().map_recompute_pending());
    // And with nothing pending, a pose is only kept.
    step(&mut n, 10 * S, OrderingMsg::Pose(VEHICLE));
    assert_eq!(n.recomputations(), 3);
}

#[test]
fn a_map_before_the_first_pose_is_used_when_the_pose_comes() {
    let mut n = node();
    let mut w = Window::new();
    assert!(step(&mut n, 0, w.occupy(&[(60, 40)])).is_empty());
    assert!(step(&mut n, 0, OrderingMsg::Victims(victims())).is_empty());
    assert!(step(&mut n, 0, OrderingMsg::Pose(VEHICLE)).len() == 1);
    assert_eq!(n.recomputations(), 1);
}

#[test]
fn the_same_inputs_give_the_same_emissions() {
    let run = |msgs: Vec<(u64, OrderingMsg)>| {
        let mut n = node();
        let mut emitted = Vec::new();
        for (t, m) in msgs {
            n.handle(t, m, &mut |u| emitted.push(u));
        }
        (emitted, n.recomputations(), n.reached().to_vec())
    };
    let a = run(script());
    let b = run(script());
    assert!(a.0.len() >= 3, "the script changes the order: {} updates", a.0.len());
    assert_eq!(a.2.len(), 1, "the script reaches a victim");
    assert_eq!(a, b);
}

#[test]
fn an_unreachable_victim_is_given_up_and_with_none_left_there_is_no_target() {
    let mut w = Window::new();
    let (mut n, first) = started(&mut w);
    let target = first.first_victim().unwrap();
    let other = first.second_victim().unwrap();
    let next = step(&mut n, S, OrderingMsg::Unreachable(target));
    assert_eq!(next.len(), 1);
    assert_eq!((next[0].first_victim(), next[0].second_victim()), (Some(other), None));
    assert_eq!(n.unreachable(), &[target]);
    assert!(step(&mut n, 2 * S, OrderingMsg::Unreachable(target)).is_empty(), "once is enough");
    // The victim list arriving again does not bring it back.
    assert!(step(&mut n, 3 * S, OrderingMsg::Victims(victims())).is_empty());
    let last = step(&mut n, 4 * S, OrderingMsg::Unreachable(other));
    assert_eq!(last.len(), 1);
    assert_eq!(last[0].first_victim(), None, "nothing left: the planner goes idle and the cart holds");
    assert!(n.reached().is_empty());
}
