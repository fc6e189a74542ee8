fn main() {
    let mut p = elevib::Params::paper();
    p.machine.rubber_lower_c = 0.0;
    p.machine.rubber_upper_c = 0.0;
    p.car.hitch_c = 0.0;
    p.car.floor_c = 0.0;
    p.counterweight.hitch_c = 0.0;
    p.tension_sheave.damping = 0.0;
    p.hoist_rope.damping_beta = 0.0;
    p.comp_rope.damping_beta = 0.0;
    let model = elevib::Model::new(&p).unwrap();
    println!("{:?}", elevib::reduced::Reduced::from_model(&model).err());
    let p = elevib::Params::paper();
    let model = elevib::Model::new(&p).unwrap();
    let r = elevib::reduced::Reduced::from_model(&model).unwrap();
    for m in &r.modes {
        print!("{:.1}{:+.1}i ", m.lambda.re, m.lambda.im);
    }
    println!();
}
