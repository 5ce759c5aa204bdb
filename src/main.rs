//! The `teleassist` command line.

fn main() {
    println!("teleassist");
}
