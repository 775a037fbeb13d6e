/*
 * The closed loop through the C API, as a C user writes it: the controller (DdwmrController)
 * and the simulated robot (DdwmrPlant) in static storage, the scenario's load/supply steps
 * applied from C, every tick's record hashed with the core's record hash. Each run must end on
 * the golden hash of the Rust Simulation (tests/golden/record_hashes.json): the same bits.
 * A CONTROLLER written "switched:f32" or "average:f32" runs the single-precision controller
 * (cc.precision = DDWMR_PRECISION_F32) against the golden file's runs_f32.
 * Then the API's error and safety paths are checked.
 *
 * Usage: closed_loop SCENARIO CONTROLLER TICKS HASH [SCENARIO CONTROLLER TICKS HASH ...]
 * (SCENARIO "prototype:SEED": the nominal run with the prototype's sensors, run_raw below)
 * Built and run by scripts/c_api.sh. Exit code 0 only if every check passes.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ddwmr.h"

static DdwmrController ctrl;
static DdwmrPlant plant;
static int failures;

#define CHECK(cond, ...)                                      \
    do {                                                      \
        if (!(cond)) {                                        \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
            fprintf(stderr, __VA_ARGS__);                     \
            fputc('\n', stderr);                              \
            failures++;                                       \
        }                                                     \
    } while (0)

/* One change of the plant's load (R) or supply (E) factors on both converters. */
typedef struct {
    double t;
    int load; /* 1: R, 0: E */
    double scale;
} Event;

/* The built-in scenarios (paper Tables 2 and 3): steps at 3 s, back at 8 s, again at 13 s. */
static int scenario_events(const char *name, Event ev[3]) {
    if (strcmp(name, "nominal") == 0) return 0;
    int load = strcmp(name, "load-steps") == 0;
    if (!load && strcmp(name, "supply-steps") != 0) return -1;
    double s = load ? 0.09 : 0.65;
    ev[0] = (Event){3.0, load, s};
    ev[1] = (Event){8.0, load, 1.0};
    ev[2] = (Event){13.0, load, s};
    return 3;
}

static void init_loop(uint32_t kind, uint32_t precision, int reserve_load) {
    DdwmrControllerConfig cc;
    DdwmrPlantConfig pc;
    DdwmrError err;
    ddwmr_controller_config_default(&cc, kind);
    cc.precision = precision;
    ddwmr_plant_config_default(&pc);
    if (reserve_load) {
        pc.reserve_count = 1;
        pc.reserve_r_scales[0] = 0.09;
    }
    int s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_OK, "controller_init: %s %s", ddwmr_status_name(s), err.param);
    s = ddwmr_plant_init(&plant, &pc, &err);
    CHECK(s == DDWMR_OK, "plant_init: %s %s", ddwmr_status_name(s), err.param);
}

/* One tick of the loop; returns the controller's output and mixes the tick's record into h. */
static DdwmrOutput tick(DdwmrHash *h) {
    DdwmrPlantState s;
    DdwmrMeasurement m;
    DdwmrOutput o;
    ddwmr_plant_state(&plant, &s);
    ddwmr_plant_measure(&plant, &m);
    ddwmr_controller_step(&ctrl, &m, &o);
    DdwmrRecord r = {
        .tick = o.tick,
        .t = o.t,
        .pose = {s.x, s.y, s.phi},
        .pose_ref = {o.x_ref, o.y_ref, o.phi_ref},
        .e = {o.e[0], o.e[1], o.e[2]},
        .omega = {s.omega[0], s.omega[1]},
        .omega_ref = {o.omega_ref[0], o.omega_ref[1]},
        .v = {s.v[0], s.v[1]},
        .v_ref = {o.theta[0], o.theta[1]},
        .i = {s.i[0], s.i[1]},
        .ia = {s.ia[0], s.ia[1]},
        .low = {o.low[0], o.low[1]},
        .u = {o.u[0], o.u[1]},
        .saturation = o.saturation,
        .fault = o.fault,
    };
    ddwmr_hash_push(h, &r);
    ddwmr_plant_step(&plant, o.u[0], o.u[1]);
    return o;
}

static uint64_t run(const char *scenario, uint32_t kind, uint32_t precision, uint64_t ticks) {
    Event ev[3];
    int n = scenario_events(scenario, ev);
    CHECK(n >= 0, "unknown scenario %s", scenario);
    init_loop(kind, precision, n > 0 && ev[0].load);
    const double rate = 50000.0;
    DdwmrHash h;
    ddwmr_hash_init(&h);
    int next = 0;
    uint64_t ran = 0;
    for (uint64_t k = 0; k < ticks; k++) {
        /* An event at t applies from the first tick k with k/rate >= t (here t*rate is whole). */
        if (next < n && (double)k >= ev[next].t * rate) {
            double one[2] = {1.0, 1.0}, f[2] = {ev[next].scale, ev[next].scale};
            ddwmr_plant_set_scales(&plant, ev[next].load ? f : one, ev[next].load ? one : f);
            next++;
        }
        ran += tick(&h).outcome == DDWMR_RAN;
    }
    CHECK(ran == ticks, "%s: the controller ran on %" PRIu64 " of %" PRIu64 " ticks", scenario, ran, ticks);
    return ddwmr_hash_finish(&h);
}

/*
 * The nominal run with the paper's prototype sensors (noise seed `seed`) as a board runs it:
 * the simulated plant's sensor hardware gives raw samples (encoder counter registers, ADC
 * codes, after the sample delay; the plant applies the actuation delay), the controller decodes
 * them (ddwmr_controller_step_raw: the core's decoder). Each record is followed in the hash by
 * what the controller saw, as the Rust Simulation's records carry it
 * (tests/golden/prototype_hashes.json, hardware "sensors").
 */
static uint64_t run_raw(uint32_t kind, uint64_t ticks, uint64_t seed) {
    DdwmrControllerConfig cc;
    DdwmrPlantConfig pc;
    DdwmrError err;
    ddwmr_controller_config_default(&cc, kind);
    ddwmr_plant_config_default(&pc);
    CHECK(ddwmr_sensor_config_prototype(&cc.sensors) == DDWMR_OK, "prototype preset");
    pc.sensors = cc.sensors;
    pc.seed = seed;
    int s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_OK, "controller_init (prototype): %s %s", ddwmr_status_name(s), err.param);
    s = ddwmr_plant_init(&plant, &pc, &err);
    CHECK(s == DDWMR_OK, "plant_init (prototype): %s %s", ddwmr_status_name(s), err.param);
    DdwmrRawSample raw;
    ddwmr_plant_rest_sample(&plant, &raw);
    CHECK(ddwmr_controller_prime_raw(&ctrl, &raw) == DDWMR_OK, "prime_raw");
    DdwmrHash h;
    ddwmr_hash_init(&h);
    uint64_t ran = 0;
    int codes_whole = 1;
    for (uint64_t k = 0; k < ticks; k++) {
        DdwmrPlantState st;
        DdwmrMeasurement seen;
        DdwmrOutput o;
        ddwmr_plant_state(&plant, &st);
        ddwmr_plant_sense(&plant, &raw);
        codes_whole &= raw.v[0] == floor(raw.v[0]) && raw.i[1] == floor(raw.i[1]);
        ddwmr_controller_step_raw(&ctrl, &raw, &o);
        ddwmr_controller_measurement(&ctrl, &seen);
        DdwmrRecord r = {
            .tick = o.tick,
            .t = o.t,
            .pose = {st.x, st.y, st.phi},
            .pose_ref = {o.x_ref, o.y_ref, o.phi_ref},
            .e = {o.e[0], o.e[1], o.e[2]},
            .omega = {st.omega[0], st.omega[1]},
            .omega_ref = {o.omega_ref[0], o.omega_ref[1]},
            .v = {st.v[0], st.v[1]},
            .v_ref = {o.theta[0], o.theta[1]},
            .i = {st.i[0], st.i[1]},
            .ia = {st.ia[0], st.ia[1]},
            .low = {o.low[0], o.low[1]},
            .u = {o.u[0], o.u[1]},
            .saturation = o.saturation,
            .fault = o.fault,
        };
        ddwmr_hash_push(&h, &r);
        ddwmr_hash_push_measured(&h, &seen);
        ddwmr_plant_step(&plant, o.u[0], o.u[1]);
        ran += o.outcome == DDWMR_RAN;
    }
    CHECK(ran == ticks, "prototype: the controller ran on %" PRIu64 " of %" PRIu64 " ticks", ran, ticks);
    CHECK(codes_whole, "prototype: the raw ADC readings are whole codes");
    /* A bad enumeration in the chain is named. */
    cc.sensors.pose = 9;
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_BAD_ENUM && strcmp(err.param, "sensors.pose") == 0, "pose 9: %s %s", ddwmr_status_name(s), err.param);
    return ddwmr_hash_finish(&h);
}

/* Configuration errors come back as a code plus the parameter's name and value. */
static void check_errors(void) {
    DdwmrControllerConfig cc;
    DdwmrError err;
    int s;

    ddwmr_controller_config_default(&cc, DDWMR_SWITCHED);
    cc.nominal.buck[0].r = -5.0;
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_NOT_POSITIVE && err.status == s, "negative R: %s", ddwmr_status_name(s));
    CHECK(strcmp(err.param, "buck_r.R") == 0 && err.value == -5.0, "negative R names %s = %g", err.param, err.value);

    ddwmr_controller_config_default(&cc, DDWMR_AVERAGE);
    cc.rate_hz = NAN;
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_NOT_FINITE && strcmp(err.param, "rate_hz") == 0, "NaN rate: %s %s", ddwmr_status_name(s), err.param);

    ddwmr_controller_config_default(&cc, 7);
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_BAD_ENUM && strcmp(err.param, "kind") == 0 && err.value == 7.0, "kind 7: %s", err.param);

    ddwmr_controller_config_default(&cc, DDWMR_SWITCHED);
    cc.segments[2].t0 += 0.5; /* no longer starts where segment 1 ends */
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_NOT_CONTIGUOUS && err.index == 2, "gap: %s index %d", ddwmr_status_name(s), err.index);

    ddwmr_controller_config_default(&cc, DDWMR_SWITCHED);
    cc.precision = 3;
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_BAD_ENUM && strcmp(err.param, "precision") == 0 && err.value == 3.0, "precision 3: %s", err.param);

    ddwmr_controller_config_default(&cc, DDWMR_SWITCHED);
    cc.struct_size = 8;
    s = ddwmr_controller_init(&ctrl, &cc, &err);
    CHECK(s == DDWMR_ERR_STRUCT_SIZE && strcmp(err.param, "struct_size") == 0, "struct_size 8: %s", ddwmr_status_name(s));

    DdwmrPlantConfig pc;
    ddwmr_plant_config_default(&pc);
    pc.truth.motor[1].k = 2.0; /* K above 1/k_e: negative friction */
    s = ddwmr_plant_init(&plant, &pc, &err);
    CHECK(s == DDWMR_ERR_NEGATIVE_FRICTION && strcmp(err.param, "motor_l.K") == 0, "K: %s %s", ddwmr_status_name(s), err.param);

    CHECK(ddwmr_controller_init(NULL, &cc, &err) == DDWMR_ERR_NULL && strcmp(err.param, "storage") == 0, "NULL storage");
    CHECK(ddwmr_controller_init(&ctrl, NULL, NULL) == DDWMR_ERR_NULL, "NULL cfg, NULL err");

    static DdwmrController zeroed;
    DdwmrMeasurement m = {0};
    DdwmrOutput o;
    CHECK(ddwmr_controller_step(&zeroed, &m, &o) == DDWMR_ERR_NOT_INITIALISED, "step on zeroed storage");
    CHECK(strcmp(ddwmr_status_name(DDWMR_ERR_NOT_INITIALISED), "DDWMR_ERR_NOT_INITIALISED") == 0, "status name");
}

/* Dropped samples hold the command, a long gap trips the watchdog, reset starts over. */
static void check_safety(void) {
    DdwmrHash a, b;
    init_loop(DDWMR_SWITCHED, DDWMR_PRECISION_F64, 0);
    ddwmr_hash_init(&a);
    for (int k = 0; k < 20000; k++) tick(&a);

    DdwmrMeasurement none = {0};
    DdwmrOutput o, held;
    ddwmr_controller_step(&ctrl, NULL, &held);
    CHECK(held.outcome == DDWMR_HELD && held.held == 1, "NULL measurement holds (outcome %u)", held.outcome);
    for (int k = 0; k < 300; k++) ddwmr_controller_step(&ctrl, &none, &o); /* 6 ms at 50 kHz > 5 ms */
    CHECK(o.outcome == DDWMR_SAFE && o.safe_cause == DDWMR_SAFE_WATCHDOG && o.fault, "watchdog trips");
    CHECK(o.u[0] == 0.0 && o.u[1] == 0.0 && o.duty[0] == 0.0, "safe state opens the switches");
    DdwmrMeasurement m;
    ddwmr_plant_measure(&plant, &m);
    ddwmr_controller_step(&ctrl, &m, &o);
    CHECK(o.outcome == DDWMR_SAFE, "the safe state stays latched");

    /* After both resets the loop runs exactly as a fresh one. */
    ddwmr_controller_reset(&ctrl);
    ddwmr_plant_reset(&plant);
    ddwmr_hash_init(&a);
    for (int k = 0; k < 20000; k++) tick(&a);
    init_loop(DDWMR_SWITCHED, DDWMR_PRECISION_F64, 0);
    ddwmr_hash_init(&b);
    for (int k = 0; k < 20000; k++) tick(&b);
    CHECK(ddwmr_hash_finish(&a) == ddwmr_hash_finish(&b), "reset = fresh");

    ddwmr_controller_enter_safe_state(&ctrl);
    ddwmr_plant_measure(&plant, &m);
    ddwmr_controller_step(&ctrl, &m, &o);
    CHECK(o.outcome == DDWMR_SAFE && o.safe_cause == DDWMR_SAFE_EXTERNAL, "external safe state");

    CHECK(ddwmr_controller_size() <= DDWMR_CONTROLLER_SIZE && ddwmr_plant_size() <= DDWMR_PLANT_SIZE, "sizes");
    CHECK(ddwmr_abi_version() == DDWMR_ABI_VERSION, "ABI version");
}

int main(int argc, char **argv) {
    if (argc < 5 || (argc - 1) % 4 != 0) {
        fprintf(stderr, "usage: %s SCENARIO CONTROLLER TICKS HASH [...]\n", argv[0]);
        return 2;
    }
    for (int a = 1; a + 3 < argc; a += 4) {
        const char *scenario = argv[a], *controller = argv[a + 1];
        uint64_t ticks = strtoull(argv[a + 2], NULL, 10);
        uint64_t want = strtoull(argv[a + 3], NULL, 16);
        uint32_t kind = strncmp(controller, "average", 7) == 0 ? DDWMR_AVERAGE : DDWMR_SWITCHED;
        uint32_t precision = strstr(controller, ":f32") ? DDWMR_PRECISION_F32 : DDWMR_PRECISION_F64;
        /* "prototype:SEED": the nominal run with the prototype's sensors, through raw samples. */
        uint64_t got = strncmp(scenario, "prototype:", 10) == 0
                           ? run_raw(kind, ticks, strtoull(scenario + 10, NULL, 10))
                           : run(scenario, kind, precision, ticks);
        printf("c-api %-13s %-12s %7" PRIu64 " %016" PRIx64 " %s\n", scenario, controller, ticks, got,
               got == want ? "ok" : "MISMATCH");
        CHECK(got == want, "%s/%s: %016" PRIx64 " != golden %016" PRIx64, scenario, controller, got, want);
    }
    check_errors();
    check_safety();
    printf("c-api sizes: controller %zu of %d bytes, plant %zu of %d bytes\n", ddwmr_controller_size(),
           DDWMR_CONTROLLER_SIZE, ddwmr_plant_size(), DDWMR_PLANT_SIZE);
    if (failures) {
        fprintf(stderr, "%d C API check(s) failed\n", failures);
        return 1;
    }
    printf("c-api: all checks passed\n");
    return 0;
}
