//! Text, JSON and CSV reports of a snapshot.
