// A negative cost weight: an error at the number (its `-`).
fn main() {
    let _ = crocus_macros::problem! {
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dt: 0.01,
        costs: {ctrlReg: {residual: control, weight: -0.1}},
        phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [ctrlReg]}],
    };
}
