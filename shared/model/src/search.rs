//! How hard the searches over release states look: the landing curve ([`crate::curve`]), the
//! reachable orientations ([`crate::reach`]) and the inverse ([`crate::inverse`]) all take a
//! [`SearchOptions`].

/// How hard to search for release states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Scan points over θ_t across (−π/2, π/2) for the ideal seeds of each θ̇_t.
    pub theta_seeds: usize,
    /// Grid points of θ̇_t along the landing curve, up to θ̇_max.
    pub speed_seeds: usize,
    /// How far beyond θ̇_max to look for the diagnosis of an unreachable goal.
    pub speed_search_factor: f64,
    /// Extra turns k of φ tried in each sense.
    pub max_turns: i32,
    /// Longest flight considered, s.
    pub flight_time_max: f64,
    /// Newton iterations per seed.
    pub max_iter: usize,
    /// Residual at which Newton stops, in m, rad and m/s.
    pub tolerance: f64,
    /// Threads tracing the landing curve, 0 for one per core. The result does not depend on it.
    pub threads: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            theta_seeds: 48,
            speed_seeds: 40,
            speed_search_factor: 3.0,
            max_turns: 2,
            flight_time_max: 3.0,
            max_iter: 30,
            tolerance: 1e-10,
            threads: 0,
        }
    }
}
