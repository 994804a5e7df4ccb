//! Issue 16's hostile inputs to the identifier's API: unknown header units, a trigger time
//! outside the record, the time column chosen as the output, and inputs without end.

use piezogrip_ident::*;
use proptest::prelude::*;

fn csv(header: &str) -> String {
    let mut s = format!("{header}\n");
    for k in 0..40 {
        let t = k as f64;
        s.push_str(&format!(
            "{t},{}\n",
            if k < 10 {
                0.0
            } else {
                1.0 - (-(t - 10.0) / 5.0).exp()
            }
        ));
    }
    s
}

#[test]
fn unknown_header_units_are_errors_listing_the_known_ones() {
    for unit in ["mS", "furlong", "min"] {
        let e = parse_csv(
            &csv(&format!("time ({unit}),force (V)")),
            &CsvOptions::default(),
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::UnknownUnit { .. }), "{unit}: {msg}");
        assert!(
            msg.contains(unit) && msg.contains("msec") && msg.contains("mV"),
            "{msg}"
        );
    }
    // Known spellings scale the column; the independent check is the factor itself.
    for (unit, f) in [("msec", 1e-3), ("Sec", 1.0), ("ms", 1e-3), ("us", 1e-6)] {
        let r = parse_csv(
            &csv(&format!("time ({unit}),force (V)")),
            &CsvOptions::default(),
        )
        .unwrap();
        assert_eq!(r.time[3], 3.0 * f, "{unit}");
    }
    // A units row with an unknown unit is refused too.
    let mut text = csv("time,force");
    text = text.replacen("\n", "\nmS,V\n", 1);
    assert!(matches!(
        parse_csv(&text, &CsvOptions::default()),
        Err(Error::UnknownUnit { .. })
    ));
}

#[test]
fn output_column_equal_to_time_column_is_refused() {
    let opts = CsvOptions {
        output: Column::Index(1),
        ..CsvOptions::default()
    };
    let e = parse_csv(&csv("time,force"), &opts).unwrap_err();
    assert!(matches!(e, Error::SameColumn { .. }), "{e}");
    assert!(e.to_string().contains("time column"));
}

#[test]
fn trigger_time_outside_the_record_is_refused() {
    let rec = parse_csv(&csv("time,force"), &CsvOptions::default()).unwrap();
    for t0 in [-5.0, 39.0, 1e9] {
        let e = StepRecord::from_record(
            &rec,
            &StepOptions {
                trigger_time: Some(t0),
                amplitude: Some(1.0),
                ..StepOptions::default()
            },
        )
        .unwrap_err();
        assert!(matches!(e, Error::OutsideRecord { .. }), "{t0}: {e}");
        let e = fit_rate_sensor(
            &rec,
            &SensorFitOptions {
                trigger_time: Some(t0),
                ..SensorFitOptions::default()
            },
        )
        .unwrap_err();
        assert!(matches!(e, Error::OutsideRecord { .. }), "{t0}: {e}");
    }
}

#[test]
fn endless_reader_stops_at_the_limit() {
    let e = read_csv_limited(std::io::repeat(b'0'), &CsvOptions::default(), 1 << 16).unwrap_err();
    assert_eq!(e, Error::InputTooLarge { limit: 1 << 16 });
}

proptest! {
    /// Any header unit: a known scale or an UnknownUnit error, never a silent SI reading of a
    /// unit outside the list.
    #[test]
    fn any_unit_is_known_or_refused(unit in "[a-zA-Zµ]{1,6}") {
        let r = parse_csv(&csv(&format!("time ({unit}),force")), &CsvOptions::default());
        match (unit_scale(&unit), r) {
            (Some(f), Ok(rec)) => prop_assert_eq!(rec.time[1], f),
            (None, Err(Error::UnknownUnit { .. })) => {}
            (k, r) => prop_assert!(false, "{unit}: scale {k:?}, result {r:?}"),
        }
    }

    /// Any bytes: the reader returns.
    #[test]
    fn any_bytes_return(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        let _ = read_csv(&bytes[..], &CsvOptions::default());
    }
}
