// A required top-level key missing: an error at the whole macro call.
fn main() {
    let _ = crocus_macros::problem! {
        robot: {urdf: "problems/robots/solo12.urdf", base: free_flyer},
        dt: 0.01,
        phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]}],
    };
}
