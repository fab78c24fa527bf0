// A misspelt top-level key: an error at the key, with the closest known key.
fn main() {
    let _ = crocus_macros::problem! {
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dtt: 0.01,
        costs: {ctrlReg: {residual: control, weight: 0.1}},
        phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [ctrlReg]}],
    };
}
