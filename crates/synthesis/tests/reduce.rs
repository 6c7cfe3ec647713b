//! Reduced-order controllers of the paper's plain design: accepted only with a stable closed
//! loop, the closed-loop norm and the reduction's error bound checked independently, bad and
//! destabilising orders refused with typed errors.

mod common;

use common::paper::{design_plant, NCON, NMEAS};
use faer::Mat;
use plumb_lti::{BalredMethod, ReducedOrder, StateSpace};
use plumb_synthesis::{hinfsyn, reduce_controller, HinfOptions, SynthesisError};

fn difference(k: &StateSpace, kr: &StateSpace) -> StateSpace {
    let neg = StateSpace::new(
        kr.a.clone(),
        kr.b.clone(),
        &kr.c * faer::Scale(-1.0),
        &kr.d * faer::Scale(-1.0),
    )
    .unwrap();
    k.parallel(&neg).unwrap()
}

#[test]
fn reduced_controllers_are_verified_on_the_closed_loop() {
    let p = design_plant(false, false);
    let sol = hinfsyn(&p, NMEAS, NCON, &HinfOptions::default()).unwrap();
    let k = &sol.controller;
    assert_eq!(k.nstates(), 10);
    assert!(sol.controller_stable);
    for method in [BalredMethod::Truncate, BalredMethod::MatchDc] {
        let r = reduce_controller(&p, NMEAS, NCON, k, ReducedOrder::Order(8), method).unwrap();
        assert_eq!(r.controller.nstates(), 8);
        assert_eq!(r.full_order, 10);
        assert_eq!(r.controller.input_names, k.input_names);
        // the reference's closed loop (tests/common/oracle.rs): stable, its swept norm the
        // reported one
        let (stable, norm) = common::closed_loop_norm(&p, &r.controller, NMEAS, NCON);
        assert!(stable);
        // seen 2e-14, 100x that
        assert!((norm / r.achieved_norm - 1.0).abs() < 2e-12);
        // the bound on the controller error holds (the full controller is stable here),
        // with the error swept by the reference (a lower bound)
        let e = common::oracle::hinf_sweep(&common::oracle::Sys::of(&difference(k, &r.controller)))
            .norm;
        assert!(
            e <= r.bound * (1.0 + 1e-8),
            "{method:?}: ||K - Kr|| {e:e} > {:e}",
            r.bound
        );
        println!(
            "{method:?} order 8: closed-loop norm {:.4} (full {:.4}), ||K - Kr|| {e:.3e} <= {:.3e}",
            r.achieved_norm, sol.achieved_norm, r.bound
        );
    }
    let r = reduce_controller(
        &p,
        NMEAS,
        NCON,
        k,
        ReducedOrder::ErrorBound(0.02),
        BalredMethod::Truncate,
    )
    .unwrap();
    assert!(r.bound <= 0.02 && r.controller.nstates() < 10);
}

#[test]
fn bad_and_destabilising_orders_are_typed_errors() {
    let p = design_plant(false, false);
    let k = hinfsyn(&p, NMEAS, NCON, &HinfOptions::default())
        .unwrap()
        .controller;
    for order in [10, 11] {
        match reduce_controller(
            &p,
            NMEAS,
            NCON,
            &k,
            ReducedOrder::Order(order),
            BalredMethod::MatchDc,
        ) {
            Err(SynthesisError::ReductionOrder {
                order: o, full: 10, ..
            }) => assert_eq!(o, order),
            other => panic!("order {order}: {:?}", other.map(|r| r.achieved_norm)),
        }
    }
    // balanced truncation to 3 states loses the closed loop of this design
    match reduce_controller(
        &p,
        NMEAS,
        NCON,
        &k,
        ReducedOrder::Order(3),
        BalredMethod::Truncate,
    ) {
        Err(SynthesisError::ReducedUnstable {
            order: 3,
            max_real_pole,
        }) => {
            assert!(max_real_pole > 0.0)
        }
        other => panic!("{:?}", other.map(|r| r.achieved_norm)),
    }
    // a static controller cannot be reduced
    let gain = StateSpace::gain(Mat::zeros(NCON, NMEAS)).unwrap();
    assert!(matches!(
        reduce_controller(
            &p,
            NMEAS,
            NCON,
            &gain,
            ReducedOrder::Order(0),
            BalredMethod::Truncate
        ),
        Err(SynthesisError::ReductionOrder { full: 0, .. })
    ));
}
