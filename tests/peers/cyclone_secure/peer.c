/* A secured Cyclone DDS participant for tests/peers/test_cyclone_security.py: Debian's
 * libddsc (0.10.2) with its DDS Security plugins (authentication PKI-DH, access control,
 * AES-GCM crypto), configured from an SROS2 enclave directory the way rmw_cyclonedds does it
 * (participant QoS properties `dds.sec.*` naming the enclave's six files as `file:` URIs;
 * rmw_cyclonedds_cpp/src/rmw_node.cpp, configure_qos_for_security). It subscribes to the
 * node's imu/data_raw and vibration (best effort, rmw_qos_profile_sensor_data), ground_truth
 * and /diagnostics (reliable, the default profile), may publish crack_depth (reliable, keep
 * last 10), and prints one JSON line of what it saw. XCDR1 on the wire, as rmw_cyclonedds.
 *
 *   cyclone_secure_peer --domain N [--namespace /gb] [--duration-s 12] [--enclave-dir DIR]
 *                       [--publish-crack-depth M]
 *
 * Output (stdout, one line at the end): {"participant": "ok" | "error: ...", "publisher":
 * null | "ok" | "refused: ...", "imu": N, "imu_samples": [the first 40, decoded],
 * "imu_mean_linear_acceleration": [x, y, z], "imu_stamp_regressions": N, "imu_step_ns":
 * [min, max], "vibration": N, "vibration_samples": [...], "ground_truth": N, "crack_depths_m": [...],
 * "diagnostics": N, "diagnostic_names": [...], "published": N}. Exit 0 whenever the
 * participant could be judged (a refused participant or writer is a result), 2 for bad flags.
 * CYCLONEDDS_URI (tracing, e.g. <Tracing><Verbosity>finest</Verbosity>) is read by libddsc.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"
#include "ros_types.h"

#define MAX_KEPT 40       /* decoded samples kept per topic for the report */
#define TAKE_BATCH 256
#define MAX_NAMES 16

static void usage(void) {
    fprintf(stderr,
            "usage: cyclone_secure_peer --domain N [--namespace NS] [--duration-s S] "
            "[--enclave-dir DIR] [--publish-crack-depth M]\n");
    exit(2);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A JSON string literal of s (frame ids and status names are plain ASCII here, but escape
 * what JSON requires anyway). */
static void json_string(FILE *out, const char *s) {
    fputc('"', out);
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(out, "\\%c", c);
        else if (c < 0x20)
            fprintf(out, "\\u%04x", c);
        else
            fputc(c, out);
    }
    fputc('"', out);
}

/* The DDS topic name of a ROS topic: rt/ + the namespace + the relative name; absolute names
 * (/diagnostics) ignore the namespace (ROS 2 design article "Topic and Service name mapping
 * to DDS"). */
static void dds_topic_name(char *buf, size_t size, const char *ns, const char *name) {
    if (name[0] == '/')
        snprintf(buf, size, "rt%s", name);
    else if (strcmp(ns, "/") == 0)
        snprintf(buf, size, "rt/%s", name);
    else
        snprintf(buf, size, "rt%s/%s", ns, name);
}

/* rmw_cyclonedds's security properties: the plugins of libddsc and the enclave's files. */
static dds_qos_t *secured_participant_qos(const char *enclave_dir) {
    static const struct {
        const char *property;
        const char *file;
    } files[] = {
        {"dds.sec.auth.identity_ca", "identity_ca.cert.pem"},
        {"dds.sec.auth.identity_certificate", "cert.pem"},
        {"dds.sec.auth.private_key", "key.pem"},
        {"dds.sec.access.permissions_ca", "permissions_ca.cert.pem"},
        {"dds.sec.access.governance", "governance.p7s"},
        {"dds.sec.access.permissions", "permissions.p7s"},
    };
    dds_qos_t *qos = dds_create_qos();
    dds_qset_prop(qos, "dds.sec.auth.library.path", "dds_security_auth");
    dds_qset_prop(qos, "dds.sec.auth.library.init", "init_authentication");
    dds_qset_prop(qos, "dds.sec.auth.library.finalize", "finalize_authentication");
    dds_qset_prop(qos, "dds.sec.crypto.library.path", "dds_security_crypto");
    dds_qset_prop(qos, "dds.sec.crypto.library.init", "init_crypto");
    dds_qset_prop(qos, "dds.sec.crypto.library.finalize", "finalize_crypto");
    dds_qset_prop(qos, "dds.sec.access.library.path", "dds_security_ac");
    dds_qset_prop(qos, "dds.sec.access.library.init", "init_access_control");
    dds_qset_prop(qos, "dds.sec.access.library.finalize", "finalize_access_control");
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char uri[4096];
        snprintf(uri, sizeof uri, "file:%s/%s", enclave_dir, files[i].file);
        dds_qset_prop(qos, files[i].property, uri);
    }
    return qos;
}

static dds_qos_t *endpoint_qos(int reliable, int32_t depth) {
    dds_qos_t *qos = dds_create_qos();
    if (reliable)
        dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    else
        dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
    dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos, 1, &xcdr1);
    return qos;
}

static dds_entity_t make_reader(dds_entity_t participant, const char *ns, const char *name,
                                const dds_topic_descriptor_t *type, int reliable) {
    char topic_name[512];
    dds_topic_name(topic_name, sizeof topic_name, ns, name);
    dds_entity_t topic = dds_create_topic(participant, type, topic_name, NULL, NULL);
    if (topic < 0)
        return topic;
    dds_qos_t *qos = endpoint_qos(reliable, 2000);
    dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
    dds_delete_qos(qos);
    return reader;
}

/* Takes every available sample of reader; calls on_sample for each valid one. */
static void take_all(dds_entity_t reader, void (*on_sample)(const void *, void *), void *ctx) {
    if (reader < 0)
        return;
    for (;;) {
        void *samples[TAKE_BATCH] = {NULL};
        dds_sample_info_t infos[TAKE_BATCH];
        dds_return_t n = dds_take(reader, samples, infos, TAKE_BATCH, TAKE_BATCH);
        if (n <= 0)
            return;
        for (dds_return_t i = 0; i < n; i++)
            if (infos[i].valid_data)
                on_sample(samples[i], ctx);
        dds_return_loan(reader, samples, n);
        if (n < TAKE_BATCH)
            return;
    }
}

struct imu_seen {
    long count;
    double sum_acceleration_mps2[3];
    int64_t last_stamp_ns;
    long stamp_regressions; /* a stamp not after the one before */
    int64_t min_step_ns, max_step_ns;
    int kept;
    sensor_msgs_msg_dds__Imu_ first[MAX_KEPT]; /* frame_id pointers replaced by copies */
    char frame_ids[MAX_KEPT][64];
};

static void on_imu(const void *sample, void *ctx) {
    const sensor_msgs_msg_dds__Imu_ *imu = sample;
    struct imu_seen *seen = ctx;
    if (seen->kept < MAX_KEPT) {
        seen->first[seen->kept] = *imu;
        snprintf(seen->frame_ids[seen->kept], sizeof seen->frame_ids[0], "%s",
                 imu->header.frame_id ? imu->header.frame_id : "");
        seen->kept++;
    }
    seen->sum_acceleration_mps2[0] += imu->linear_acceleration.x;
    seen->sum_acceleration_mps2[1] += imu->linear_acceleration.y;
    seen->sum_acceleration_mps2[2] += imu->linear_acceleration.z;
    int64_t stamp_ns = (int64_t)imu->header.stamp.sec * 1000000000 + imu->header.stamp.nanosec;
    if (seen->count > 0) {
        int64_t step = stamp_ns - seen->last_stamp_ns;
        if (step <= 0)
            seen->stamp_regressions++;
        if (seen->count == 1 || step < seen->min_step_ns)
            seen->min_step_ns = step;
        if (seen->count == 1 || step > seen->max_step_ns)
            seen->max_step_ns = step;
    }
    seen->last_stamp_ns = stamp_ns;
    seen->count++;
}

struct vibration_kept {
    int32_t sec;
    uint32_t nanosec;
    char frame_id[64];
    double sample_rate_hz;
    uint64_t first_sample_index;
    uint32_t samples;
    uint32_t samples_y, samples_z;
    double mean_z_mps2;
    double noise_stddev_mps2;
};

struct vibration_seen {
    long count;
    int kept;
    struct vibration_kept first[MAX_KEPT];
};

static void on_vibration(const void *sample, void *ctx) {
    const gearbox_sim_msg_dds__VibrationBatch_ *batch = sample;
    struct vibration_seen *seen = ctx;
    if (seen->kept < MAX_KEPT) {
        struct vibration_kept *k = &seen->first[seen->kept++];
        k->sec = batch->header.stamp.sec;
        k->nanosec = batch->header.stamp.nanosec;
        snprintf(k->frame_id, sizeof k->frame_id, "%s",
                 batch->header.frame_id ? batch->header.frame_id : "");
        k->sample_rate_hz = batch->sample_rate_hz;
        k->first_sample_index = batch->first_sample_index;
        k->samples = batch->accel_x_mps2._length;
        k->samples_y = batch->accel_y_mps2._length;
        k->samples_z = batch->accel_z_mps2._length;
        double sum = 0.0;
        for (uint32_t i = 0; i < batch->accel_z_mps2._length; i++)
            sum += batch->accel_z_mps2._buffer[i];
        k->mean_z_mps2 = batch->accel_z_mps2._length ? sum / batch->accel_z_mps2._length : 0.0;
        k->noise_stddev_mps2 = batch->noise_stddev_mps2;
    }
    seen->count++;
}

struct truth_seen {
    long count;
    int kept;
    double crack_depths_m[MAX_KEPT]; /* distinct values, in order of arrival */
};

static void on_truth(const void *sample, void *ctx) {
    const gearbox_sim_msg_dds__GearboxState_ *state = sample;
    struct truth_seen *seen = ctx;
    if (seen->kept == 0 || (seen->crack_depths_m[seen->kept - 1] != state->crack_depth_m &&
                            seen->kept < MAX_KEPT))
        seen->crack_depths_m[seen->kept++] = state->crack_depth_m;
    seen->count++;
}

struct diagnostics_seen {
    long count;
    int names;
    char name[MAX_NAMES][128];
};

static void on_diagnostics(const void *sample, void *ctx) {
    const diagnostic_msgs_msg_dds__DiagnosticArray_ *array = sample;
    struct diagnostics_seen *seen = ctx;
    for (uint32_t i = 0; i < array->status._length; i++) {
        const char *name = array->status._buffer[i].name ? array->status._buffer[i].name : "";
        int known = 0;
        for (int j = 0; j < seen->names; j++)
            known |= strcmp(seen->name[j], name) == 0;
        if (!known && seen->names < MAX_NAMES)
            snprintf(seen->name[seen->names++], sizeof seen->name[0], "%s", name);
    }
    seen->count++;
}

int main(int argc, char **argv) {
    long domain = -1;
    const char *ns = "/";
    const char *enclave_dir = NULL;
    double duration_s = 12.0;
    int publish = 0;
    double crack_depth_m = 0.0;
    for (int i = 1; i < argc; i++) {
        const char *flag = argv[i];
        if (i + 1 >= argc)
            usage();
        const char *value = argv[++i];
        char *end = NULL;
        if (strcmp(flag, "--domain") == 0) {
            domain = strtol(value, &end, 10);
            if (*end || domain < 0 || domain > 230)
                usage();
        } else if (strcmp(flag, "--namespace") == 0) {
            ns = value;
        } else if (strcmp(flag, "--duration-s") == 0) {
            duration_s = strtod(value, &end);
            if (*end || duration_s <= 0)
                usage();
        } else if (strcmp(flag, "--enclave-dir") == 0) {
            enclave_dir = value;
        } else if (strcmp(flag, "--publish-crack-depth") == 0) {
            crack_depth_m = strtod(value, &end);
            if (*end)
                usage();
            publish = 1;
        } else {
            usage();
        }
    }
    if (domain < 0)
        usage();

    dds_qos_t *pqos = enclave_dir ? secured_participant_qos(enclave_dir) : NULL;
    dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, pqos, NULL);
    if (pqos)
        dds_delete_qos(pqos);
    if (participant < 0) {
        printf("{\"participant\": ");
        char why[256];
        snprintf(why, sizeof why, "error: %s", dds_strretcode(participant));
        json_string(stdout, why);
        printf("}\n");
        return 0;
    }

    dds_entity_t imu_reader =
        make_reader(participant, ns, "imu/data_raw", &sensor_msgs_msg_dds__Imu__desc, 0);
    dds_entity_t vibration_reader = make_reader(participant, ns, "vibration",
                                                &gearbox_sim_msg_dds__VibrationBatch__desc, 0);
    dds_entity_t truth_reader = make_reader(participant, ns, "ground_truth",
                                            &gearbox_sim_msg_dds__GearboxState__desc, 1);
    dds_entity_t diagnostics_reader = make_reader(
        participant, ns, "/diagnostics", &diagnostic_msgs_msg_dds__DiagnosticArray__desc, 1);
    char readers_error[256] = "";
    if (imu_reader < 0 || vibration_reader < 0 || truth_reader < 0 || diagnostics_reader < 0)
        snprintf(readers_error, sizeof readers_error, "imu %s, vibration %s, ground_truth %s, "
                 "diagnostics %s", dds_strretcode(imu_reader < 0 ? imu_reader : 0),
                 dds_strretcode(vibration_reader < 0 ? vibration_reader : 0),
                 dds_strretcode(truth_reader < 0 ? truth_reader : 0),
                 dds_strretcode(diagnostics_reader < 0 ? diagnostics_reader : 0));

    dds_entity_t writer = 0;
    char publisher[256] = "";
    if (publish) {
        char topic_name[512];
        dds_topic_name(topic_name, sizeof topic_name, ns, "crack_depth");
        dds_entity_t topic =
            dds_create_topic(participant, &std_msgs_msg_dds__Float64__desc, topic_name, NULL, NULL);
        dds_qos_t *wqos = endpoint_qos(1, 10);
        writer = topic < 0 ? topic : dds_create_writer(participant, topic, wqos, NULL);
        dds_delete_qos(wqos);
        snprintf(publisher, sizeof publisher, "%s%s", writer < 0 ? "refused: " : "ok",
                 writer < 0 ? dds_strretcode(writer) : "");
    }

    static struct imu_seen imu;
    static struct vibration_seen vibration;
    static struct truth_seen truth;
    static struct diagnostics_seen diagnostics;
    long published = 0;
    double start = now_s();
    double next_publish = start;
    while (now_s() - start < duration_s) {
        if (publish && writer > 0 && now_s() >= next_publish) {
            std_msgs_msg_dds__Float64_ msg = {.data = crack_depth_m};
            if (dds_write(writer, &msg) == DDS_RETCODE_OK)
                published++;
            next_publish += 0.1;
        }
        take_all(imu_reader, on_imu, &imu);
        take_all(vibration_reader, on_vibration, &vibration);
        take_all(truth_reader, on_truth, &truth);
        take_all(diagnostics_reader, on_diagnostics, &diagnostics);
        dds_sleepfor(DDS_MSECS(10));
    }

    printf("{\"participant\": \"ok\", \"readers\": ");
    json_string(stdout, readers_error[0] ? readers_error : "ok");
    printf(", \"publisher\": ");
    if (publish)
        json_string(stdout, publisher);
    else
        printf("null");
    printf(", \"published\": %ld, \"imu\": %ld, \"imu_samples\": [", published, imu.count);
    for (int i = 0; i < imu.kept; i++) {
        const sensor_msgs_msg_dds__Imu_ *m = &imu.first[i];
        printf("%s{\"sec\": %d, \"nanosec\": %u, \"frame_id\": ", i ? ", " : "",
               m->header.stamp.sec, m->header.stamp.nanosec);
        json_string(stdout, imu.frame_ids[i]);
        printf(", \"orientation_covariance_0\": %.17g, \"linear_acceleration\": [%.17g, %.17g, "
               "%.17g], \"linear_acceleration_covariance_0\": %.17g}",
               m->orientation_covariance[0], m->linear_acceleration.x,
               m->linear_acceleration.y, m->linear_acceleration.z,
               m->linear_acceleration_covariance[0]);
    }
    double n = imu.count ? (double)imu.count : 1.0;
    printf("], \"imu_mean_linear_acceleration\": [%.17g, %.17g, %.17g], \"imu_last_stamp_ns\": "
           "%lld, \"imu_stamp_regressions\": %ld, \"imu_step_ns\": [%lld, %lld]",
           imu.sum_acceleration_mps2[0] / n, imu.sum_acceleration_mps2[1] / n,
           imu.sum_acceleration_mps2[2] / n, (long long)imu.last_stamp_ns, imu.stamp_regressions,
           (long long)imu.min_step_ns, (long long)imu.max_step_ns);
    printf(", \"vibration\": %ld, \"vibration_samples\": [", vibration.count);
    for (int i = 0; i < vibration.kept; i++) {
        const struct vibration_kept *k = &vibration.first[i];
        printf("%s{\"sec\": %d, \"nanosec\": %u, \"frame_id\": ", i ? ", " : "", k->sec,
               k->nanosec);
        json_string(stdout, k->frame_id);
        printf(", \"sample_rate_hz\": %.17g, \"first_sample_index\": %llu, \"samples\": [%u, %u, "
               "%u], \"mean_z_mps2\": %.17g, \"noise_stddev_mps2\": %.17g}",
               k->sample_rate_hz, (unsigned long long)k->first_sample_index, k->samples,
               k->samples_y, k->samples_z, k->mean_z_mps2, k->noise_stddev_mps2);
    }
    printf("], \"ground_truth\": %ld, \"crack_depths_m\": [", truth.count);
    for (int i = 0; i < truth.kept; i++)
        printf("%s%.17g", i ? ", " : "", truth.crack_depths_m[i]);
    printf("], \"diagnostics\": %ld, \"diagnostic_names\": [", diagnostics.count);
    for (int i = 0; i < diagnostics.names; i++) {
        if (i)
            printf(", ");
        json_string(stdout, diagnostics.name[i]);
    }
    printf("]}\n");
    fflush(stdout);
    dds_delete(participant);
    return 0;
}
