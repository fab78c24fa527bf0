// Malformed tokens: a stray token in a list (parentheses mean nothing).
fn main() {
    let _ = crocus_macros::problem! {
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dt: 0.01,
        com0: [0.1, (0.2), 0.3],
        phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]}],
    };
}
