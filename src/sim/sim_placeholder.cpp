// Placeholder so the target exists until the simulation layer lands (issue 3).
namespace andp::sim {}
