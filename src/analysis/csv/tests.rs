//! The CSV reader and the experiment it reads.
use super::*;

fn input_message(result: Result<Vec<(String, FactorialData)>, Error>) -> String {
    match result {
        Err(Error::Input(m)) => m,
        other => panic!("expected an input error, got {other:?}"),
    }
}

fn parse(text: &str) -> Vec<(String, FactorialData)> {
    match parse_csv(text, "data.csv", None) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn err(text: &str) -> String {
    input_message(parse_csv(text, "data.csv", None))
}

fn owned(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn rows_map_to_yates_order_with_row_order_replicates() {
    let parsed =
        parse("A,B,y\n1,1,4\n-1,-1,1\n+1,-1,2\n-1,1,3\n-1,-1,11\n1,-1,12\n-1,1,13\n1,1,14\n");
    assert_eq!(parsed.len(), 1);
    let (name, d) = &parsed[0];
    assert_eq!(name, "y");
    assert_eq!(d.factors, owned(&["A", "B"]));
    assert_eq!(
        d.y,
        vec![
            vec![1.0, 11.0],
            vec![2.0, 12.0],
            vec![3.0, 13.0],
            vec![4.0, 14.0]
        ]
    );
    assert!(!d.blocked);
}

#[test]
fn low_high_words_quotes_crlf_and_blank_lines() {
    let text = "\u{feff}\"speed\",Load,\"out, mm\",z\r\nLOW,low,1.5,7\r\n\r\nhigh,Low,2.5,8\r\nlow,HIGH,3.5,9\r\n\"high\",high,4.5,10";
    let parsed = parse(text);
    let names: Vec<&str> = parsed.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["out, mm", "z"]);
    let d = &parsed[0].1;
    assert_eq!(d.factors, owned(&["speed", "Load"]));
    assert_eq!(d.y, vec![vec![1.5], vec![2.5], vec![3.5], vec![4.5]]);
    assert_eq!(
        parsed[1].1.y,
        vec![vec![7.0], vec![8.0], vec![9.0], vec![10.0]]
    );
}

#[test]
fn named_factors_with_numbers_and_order() {
    // T has levels 20/80 (20 is low); the ±1 column "s" is a response
    // because --factors names the factors.
    let text = "T,P,s,y\n80,-1,1,2\n20,-1,-1,1\n20,1,1,3\n80,1,-1,4\n";
    let factors = owned(&["P", "T"]);
    let parsed = match parse_csv(text, "data.csv", Some(&factors)) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    };
    let names: Vec<&str> = parsed.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["s", "y"]);
    let d = &parsed[1].1;
    assert_eq!(d.factors, owned(&["P", "T"]));
    // (1): P low, T low → 1; a: P high, T low → 3; b: P low, T high → 2.
    assert_eq!(d.y, vec![vec![1.0], vec![3.0], vec![2.0], vec![4.0]]);

    let m = input_message(parse_csv(
        "T,y\n1,1\n2,2\n3,3\n",
        "data.csv",
        Some(&owned(&["T"])),
    ));
    assert_eq!(
        m,
        "data.csv: factor column \"T\" has 3 distinct values (\"1\", \"2\", \"3\"); a factor needs exactly two"
    );
    let m = input_message(parse_csv(
        "T,y\n1,1\nx,2\n",
        "data.csv",
        Some(&owned(&["T"])),
    ));
    assert!(
        m.starts_with("data.csv:3: column \"T\": \"x\" is not a level"),
        "{m}"
    );
    let m = input_message(parse_csv(
        "T,y\n1,1\n2,2\n",
        "data.csv",
        Some(&owned(&["Q"])),
    ));
    assert!(
        m.starts_with("data.csv: --factors names \"Q\", which is not a column"),
        "{m}"
    );
    let m = input_message(parse_csv(text, "data.csv", Some(&owned(&["P", "P"]))));
    assert!(m.contains("names \"P\" twice"), "{m}");
    // A missing configuration with numeric levels shows the numbers.
    let m = input_message(parse_csv(
        "T,P,y\n20,1,1\n80,1,2\n20,2,3\n",
        "data.csv",
        Some(&owned(&["T", "P"])),
    ));
    assert_eq!(m, "data.csv: configuration \"ab\" (T=80, P=2) is missing");
}

#[test]
fn replicate_and_block_columns() {
    let text = "block,A,y\n2,1,4\n1,-1,1\n2,-1,3\n1,1,2\n";
    let d = &parse(text)[0].1;
    assert!(d.blocked);
    assert_eq!(d.y, vec![vec![1.0, 3.0], vec![2.0, 4.0]]);
    let text = "A,Replicate,y\n1,b,4\n-1,b,3\n-1,a,1\n1,a,2\n";
    let d = &parse(text)[0].1;
    assert!(!d.blocked);
    // Non-numeric labels keep their first-appearance order.
    assert_eq!(d.y, vec![vec![3.0, 1.0], vec![4.0, 2.0]]);
    // Numeric labels are sorted: 10 after 9.
    let text = "A,replicate,y\n1,10,4\n-1,10,3\n-1,9,1\n1,9,2\n";
    assert_eq!(parse(text)[0].1.y, vec![vec![1.0, 3.0], vec![2.0, 4.0]]);

    assert_eq!(
        err("A,replicate,y\n1,1,4\n-1,1,3\n-1,2,1\n"),
        "data.csv: configuration \"a\" (A=+1) is missing from replicate \"2\""
    );
    assert_eq!(
        err("A,block,y\n1,1,4\n-1,1,3\n1,1,1\n"),
        "data.csv:4: configuration \"a\" (A=+1) appears twice in block \"1\" (also on line 2)"
    );
    assert_eq!(
        err("A,block,y\n1,,4\n"),
        "data.csv:2: column \"block\" is empty"
    );
    assert!(err("A,block,replicate,y\n1,1,1,4\n").contains("both a \"replicate\" and a \"block\""));
}

#[test]
fn every_error_names_origin_line_and_column() {
    assert_eq!(
        err("A,y\n1,2\n-1,abc\n"),
        "data.csv:3: column \"y\": \"abc\" is not a number"
    );
    assert_eq!(
        err("A,y\n1,2\n-1,NaN\n"),
        "data.csv:3: column \"y\": \"NaN\" is not a finite number"
    );
    assert_eq!(
        err("A,B,y\n1,1,1\n-1,1,2\n1,-1,3\n"),
        "data.csv: configuration \"(1)\" (A=-1, B=-1) is missing"
    );
    assert_eq!(
        err("A,y\n1,1\n-1,2\n1,3\n"),
        "data.csv: configuration \"a\" (A=+1) appears 2 times but configuration \"(1)\" (A=-1) 1 times; every configuration needs the same number of replicates"
    );
    assert_eq!(
        err("A,B\n1,1\n-1,-1\n1,-1\n-1,1\n"),
        "data.csv: no response column"
    );
    assert!(err("x,y\n1.5,2\n2.5,3\n").starts_with("data.csv: no factor column"));
    assert_eq!(
        err("A,y\n1,2,3\n"),
        "data.csv:2: 3 fields, but the header has 2"
    );
    assert_eq!(err(""), "data.csv: empty file: a header row is needed");
    assert_eq!(err("A,y\n"), "data.csv: no data rows after the header");
    assert_eq!(err("A,,y\n1,2,3\n"), "data.csv:1: column 2 has no name");
    assert_eq!(
        err("y,A,y\n1,1,1\n"),
        "data.csv:1: column \"y\" appears twice (columns 1 and 3)"
    );
    assert_eq!(
        err("A,y\n1,\"2\n"),
        "data.csv:2: a quoted field is not closed"
    );
    // text after a closing quote joins the field, which is then no number
    assert_eq!(
        err("A,y\n1,\"2\"x\n"),
        "data.csv:2: column \"y\": \"2x\" is not a number"
    );
    let wide: Vec<String> = (0..13).map(|j| format!("f{j}")).collect();
    let text = format!("{},y\n{},2.5\n", wide.join(","), vec!["1"; 13].join(","));
    assert!(err(&text).contains("13 factor columns"), "{}", err(&text));
}

#[test]
fn quoted_fields_span_lines_and_keep_line_numbers() {
    let text = "A,\"y\ny\"\n1,1\n-1,\"x\"\n";
    assert_eq!(
        err(text),
        "data.csv:4: column \"y\\ny\": \"x\" is not a number"
    );
}

#[test]
fn cr_only_line_ends_are_read_with_their_line_numbers() {
    let parsed = parse("A,B,y\r-1,-1,1\r1,-1,2\r-1,1,3\r1,1,5\r");
    assert_eq!(
        parsed[0].1.y,
        vec![vec![1.0], vec![2.0], vec![3.0], vec![5.0]]
    );
    assert_eq!(
        err("A,y\r1,2\r-1,x\r"),
        "data.csv:3: column \"y\": \"x\" is not a number"
    );
}

#[test]
fn a_mistyped_level_is_refused_not_read_as_a_response() {
    let text = "A,B,y\n-1,-1,1\n1,-1,2\n-1,1,3\n1,0.5,5\n-1,-1,1\n1,-1,2\n-1,1,3\n1,1,5\n";
    assert_eq!(
        err(text),
        "data.csv:5: column \"B\": \"0.5\" is not a level, but 7 of the column's 8 cells are \
         -1/+1: fix the level, or name the factors with --factors"
    );
}

#[test]
fn replicate_columns_are_one_name_in_any_case() {
    assert!(
        err("A,Replicate,replicate,y\n1,1,1,4\n")
            .contains("column \"replicate\" appears twice (columns 2 and 3)"),
        "{}",
        err("A,Replicate,replicate,y\n1,1,1,4\n")
    );
    let parsed = parse("A,REPLICATE,y\n1,1,4\n-1,1,3\n-1,2,1\n1,2,2\n");
    assert_eq!(parsed[0].1.y, vec![vec![3.0, 1.0], vec![4.0, 2.0]]);
}

#[test]
fn factor_columns_need_unambiguous_names() {
    let e = err("a,b,a*b,y\n-1,-1,1,1\n1,-1,-1,2\n-1,1,-1,3\n1,1,1,5\n");
    assert!(
        e.contains("column 3") && e.contains("a name is a letter"),
        "{e}"
    );
    let e = err("Error,y\n-1,1\n1,2\n");
    assert!(e.contains("is reserved"), "{e}");
}

#[test]
fn values_too_large_to_square_are_refused() {
    let e = err("A,y\n-1,1e200\n1,2\n");
    assert_eq!(
        e,
        "data.csv:2: column \"y\": 1e200 is too large: |value| must be below 1e150, \
         or its square overflows (rescale the column)"
    );
}

#[test]
fn a_wide_header_is_checked_for_duplicates_in_linear_time() {
    let n = 200_000;
    let header: Vec<String> = (0..n).map(|j| format!("c{j}")).collect();
    let start = std::time::Instant::now();
    let e = err(&format!("{},c7\n", header.join(",")));
    assert!(e.contains("column \"c7\" appears twice"), "{e}");
    assert!(
        start.elapsed() < std::time::Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
}
