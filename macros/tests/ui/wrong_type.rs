// A string where a number is expected: an error at the string.
fn main() {
    let _ = crocus_macros::problem! {
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dt: "fast",
        costs: {ctrlReg: {residual: control, weight: 0.1}},
        phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [ctrlReg]}],
    };
}
