// Malformed tokens: a string with punctuation, unquoted.
fn main() {
    let _ = crocus_macros::problem! {
        name: solo12-stand,
        robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
        x0: standing,
        dt: 0.01,
        phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]}],
    };
}
