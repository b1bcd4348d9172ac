//! The Tiger problem (Kaelbling, Littman & Cassandra 1998).
