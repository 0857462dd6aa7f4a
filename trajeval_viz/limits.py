"""The bounds on sizes a user can ask for, each from the memory and time it costs.

Measured on the shared 2-core machine; the work grows linearly in each.
"""

# Native JSON scenarios: nesting depth (the format needs 5 levels). Scenario files
# of every format: size (parsed into Python objects, a JSON or CSV file takes about
# 6 to 10 times its size in memory).
MAX_DEPTH = 32
MAX_FILE_MIB = 256

# Boundary samples N of the paper method: the Argoverse 2 reference scenario
# (31 opponents x 110 steps) takes 3.8 s and 0.6 GB at N = 4096.
MAX_SAMPLES = 4096

# The swarm. One batch of P particles holds about 0.2 MB per particle on the
# Argoverse 2 reference scenario, which evaluates about 1,600 particles/s: 1000
# particles take 0.2 GB, and 500,000 evaluations about 5 minutes (the bundled
# intersection_yield about 2 minutes).
MAX_PARTICLES = 1000
MAX_ITERATIONS = 5000
MAX_EVALUATIONS = 500_000  # particles x (iterations + 1)

# The planning grid: horizon / dt steps (1000 s at the default 0.1 s), and the
# swarm's batch memory, about 0.6 KB per particle and step for one opponent
# (more with more opponents): 1000 particles on the bundled 301-step horizon.
MAX_PLANNING_STEPS = 10_000
MAX_PARTICLE_STEPS = 350_000
PATIENCE = 25  # iterations without improvement after which the swarm stops

# Physical magnitudes a parameter (or a footprint read from a file) may take, in SI
# units: (largest value, unit, what lies beyond it), and Q's weights. A zone grows by
# speed x ttc_th plus d_safe; beyond these bounds it is larger than any road scene,
# and at 1e200 its arithmetic overflows.
MAX_EXTENT = 100.0  # m: an agent's length or width (road vehicles are below 30 m)
MAX_WEIGHT = 1e12  # w1, w2: beyond a trillion times another term's, one term is all of Q
WEIGHT_WHY = "only the weights' ratio matters, and Q must stay a float"
PARAM_BOUNDS: dict[str, tuple[float, str, str]] = {
    "ttc_th": (60.0, "s", "a minute ahead covers any encounter"),
    "d_safe": (100.0, "m", "a margin wider than a road scene"),
    "length": (MAX_EXTENT, "m", "longer than any road vehicle"),
    "width": (MAX_EXTENT, "m", "wider than any road vehicle"),
    "v_max": (100.0, "m/s", "360 km/h"),
    "a_min": (50.0, "m/s^2", "5 g"),
    "a_max": (50.0, "m/s^2", "5 g"),
    "tau_long": (1000.0, "m/s^3", "above any jerk a vehicle survives"),
    "tau_lat": (1000.0, "m/s^3", "above any jerk a vehicle survives"),
    "w1": (MAX_WEIGHT, "per s", WEIGHT_WHY),
    "w2": (MAX_WEIGHT, "", WEIGHT_WHY),
}

# The shaping functions' M, p and alpha (beta's, psi's) lie within six orders of
# magnitude of the paper's 1 and 5 either way; the exponent of beta's and psi's
# exp() saturates at MAX_EXPONENT, so that w2 C_safe <= MAX_WEIGHT M e^MAX_EXPONENT
# (2e300) and psi <= e^MAX_EXPONENT / M: Q stays a float (< 1.8e308) however vast
# the overlap or the jerk, and so does every share of it.
SHAPE_BOUNDS = (1e-6, 1e6)
MAX_EXPONENT = 650.0
