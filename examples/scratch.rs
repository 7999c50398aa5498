use ldpm::material::*;
fn main() {
    let p = TalkParams::builtin("unconfined_compression").unwrap();
    let law = TalkLaw::<On, On, Off>::new(p, TalkOptions::default()).unwrap();
    let c = law
        .prepare(&FacetGeom {
            length: 8.48595801114957,
            area: 1.0,
            diameters: [0.0; 2],
        })
        .unwrap();
    let pts = [
        [0.0005207698280989513, 0.0, 0.0, 0.0],
        [0.0, 0.0, -0.0028082434953573703, 0.0],
        [0.0; 4],
    ];
    let mut h = law.initial_history(&c);
    let mut prev = [0.0; 4];
    for q in &pts {
        for k in 1..=20 {
            let t = k as f64 / 20.0;
            let e: Vec<f64> = (0..4).map(|i| prev[i] + t * (q[i] - prev[i])).collect();
            let up = law.update(
                &c,
                &FacetStrain {
                    n: e[0],
                    m: e[1],
                    l: e[2],
                    v: e[3],
                },
                &h,
            );
            h = up.history;
        }
        prev = *q;
        println!("{:?}", h);
    }
    let a = [-0.0009011561197103666, -0.0026697444146871942, 0.0, 0.0];
    let b = [0.00277306653218426, 0.0, 0.0, 0.0];
    for i in 0..=40 {
        let t = 0.245 + 0.01 * i as f64 / 40.0;
        let e: Vec<f64> = (0..4).map(|i| a[i] + t * (b[i] - a[i])).collect();
        let fe = FacetStrain {
            n: e[0],
            m: e[1],
            l: e[2],
            v: e[3],
        };
        let s = law.stress(&c, &fe, &h);
        println!(
            "t={t:.5} en={:.3e} em={:.3e} s={:?} seg={:?}",
            e[0],
            e[1],
            s,
            law.segments(&c, &fe, &h)
        );
    }
}
