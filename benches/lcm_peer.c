/*
 * lcm_peer: the C side of `selfother bench lcm`.
 *
 * It does, with liblcm directly, exactly what the Rust harness (src/cli/bench/) does through
 * `bus::open`, and prints raw results as `key value...` lines on stdout for the harness to turn
 * into the same statistics. See benches/README.md for the design.
 *
 *   lcm_peer latency    URL SIZE COUNT WARMUP   -> "latency_ns v1 v2 ...", "lost K"
 *   lcm_peer typed-latency URL COUNT WARMUP     -> the same, for selfother_image_t
 *   lcm_peer throughput URL SIZE COUNT WINDOW   -> "sent N", "received R", "elapsed_ns T"
 *   lcm_peer codec      IMAGE_ITERS SMALL_ITERS -> "image_bytes B", "image_fnv1a H",
 *                                                  "image_encode_ns T", "image_decode_ns T",
 *                                                  and the same four for "small_"
 *
 * Structure, as in the Rust bus: the main thread publishes; a second thread runs the
 * `lcm_handle_timeout` loop and the handler, which hands results back to the main thread
 * under a mutex and condition variable. Every payload starts with a 24-byte big-endian header:
 * run tag, sequence number, send time in ns on CLOCK_MONOTONIC; messages with another tag
 * (strays from other processes on the same port) are ignored.
 *
 * Build (the harness does this itself, into target/bench-lcm/):
 *   lcm-gen -c --c-cpath G --c-hpath G lcmtypes/{image,header,contingency}.lcm
 *   cc -O2 -IG benches/lcm_peer.c G/selfother_*.c $(pkg-config --cflags --libs lcm) -lpthread
 */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "selfother_contingency_t.h"
#include "selfother_image_t.h"

#define HEADER_BYTES 24
#define LAT_CHANNEL "BENCH_LAT"
#define TPUT_CHANNEL "BENCH_TPUT"
#define TYPED_CHANNEL "BENCH_TYPED"
/* How long the latency loop waits for one message before counting it lost. */
#define LAT_TIMEOUT_NS 1000000000LL
/* How long a full throughput window may stall before its messages count as lost. */
#define WINDOW_TIMEOUT_NS 100000000LL
/* How long the throughput run waits for the last messages. */
#define DRAIN_TIMEOUT_NS 200000000LL

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 7; i >= 0; i--) {
        p[i] = (uint8_t)(v & 0xff);
        v >>= 8;
    }
}

static uint64_t get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v = (v << 8) | p[i];
    return v;
}

static void die(const char *what)
{
    fprintf(stderr, "lcm_peer: %s\n", what);
    exit(2);
}

static long parse_long(const char *s, const char *name)
{
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < 0) {
        fprintf(stderr, "lcm_peer: %s must be a non-negative integer, got '%s'\n", name, s);
        exit(2);
    }
    return v;
}

/* What the handler thread shares with the main thread. */
typedef struct {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    uint64_t tag;
    /* latency: the last sequence number received and its latency */
    int64_t last_seq;
    int64_t last_latency_ns;
    /* throughput: messages received, one past the highest sequence number, last receive time */
    int64_t received;
    int64_t next_expected;
    int64_t last_recv_ns;
    /* the handler thread runs while this is 0 */
    int stop;
    /* whether the main thread waits on cv: the handler signals only then (as in Rust) */
    int waiting;
    lcm_t *lcm;
} shared_t;

static void shared_init(shared_t *s, lcm_t *lcm, uint64_t tag)
{
    memset(s, 0, sizeof(*s));
    pthread_mutex_init(&s->mu, NULL);
    pthread_condattr_t attr;
    pthread_condattr_init(&attr);
    pthread_condattr_setclock(&attr, CLOCK_MONOTONIC);
    pthread_cond_init(&s->cv, &attr);
    pthread_condattr_destroy(&attr);
    s->tag = tag;
    s->last_seq = -1;
    s->lcm = lcm;
}

/* Waits on the condition variable until the absolute CLOCK_MONOTONIC time `deadline_ns`;
 * returns 0 on a timeout. The mutex is held. */
static int wait_until(shared_t *s, int64_t deadline_ns)
{
    struct timespec ts;
    ts.tv_sec = deadline_ns / 1000000000LL;
    ts.tv_nsec = deadline_ns % 1000000000LL;
    s->waiting = 1;
    int r = pthread_cond_timedwait(&s->cv, &s->mu, &ts);
    s->waiting = 0;
    return r != ETIMEDOUT;
}

static void *handle_loop(void *arg)
{
    shared_t *s = arg;
    for (;;) {
        pthread_mutex_lock(&s->mu);
        int stop = s->stop;
        pthread_mutex_unlock(&s->mu);
        if (stop)
            break;
        if (lcm_handle_timeout(s->lcm, 100) < 0)
            die("lcm_handle_timeout failed");
    }
    return NULL;
}

static void on_latency(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    int64_t t = now_ns();
    shared_t *s = user;
    (void)channel;
    if (rbuf->data_size < HEADER_BYTES)
        return;
    const uint8_t *p = rbuf->data;
    if (get_u64(p) != s->tag)
        return;
    int64_t seq = (int64_t)get_u64(p + 8);
    int64_t sent = (int64_t)get_u64(p + 16);
    pthread_mutex_lock(&s->mu);
    s->last_seq = seq;
    s->last_latency_ns = t - sent;
    if (s->waiting)
        pthread_cond_signal(&s->cv);
    pthread_mutex_unlock(&s->mu);
}

static void on_throughput(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    int64_t t = now_ns();
    shared_t *s = user;
    (void)channel;
    if (rbuf->data_size < HEADER_BYTES)
        return;
    const uint8_t *p = rbuf->data;
    if (get_u64(p) != s->tag)
        return;
    int64_t seq = (int64_t)get_u64(p + 8);
    pthread_mutex_lock(&s->mu);
    s->received++;
    if (seq + 1 > s->next_expected)
        s->next_expected = seq + 1;
    s->last_recv_ns = t;
    if (s->waiting)
        pthread_cond_signal(&s->cv);
    pthread_mutex_unlock(&s->mu);
}

static lcm_t *open_lcm(const char *url)
{
    lcm_t *lcm = lcm_create(url);
    if (!lcm)
        die("lcm_create failed (is the URL right? is multicast on loopback possible?)");
    return lcm;
}

static void start(shared_t *s, pthread_t *th)
{
    if (pthread_create(th, NULL, handle_loop, s) != 0)
        die("pthread_create failed");
}

static void finish(shared_t *s, pthread_t th)
{
    pthread_mutex_lock(&s->mu);
    s->stop = 1;
    pthread_mutex_unlock(&s->mu);
    pthread_join(th, NULL);
}

static uint8_t *payload(long size, uint64_t tag)
{
    if (size < HEADER_BYTES)
        die("SIZE must be at least 24 bytes");
    uint8_t *buf = malloc((size_t)size);
    if (!buf)
        die("out of memory");
    for (long i = 0; i < size; i++)
        buf[i] = (uint8_t)(i * 31 + 7);
    put_u64(buf, tag);
    return buf;
}

/* The image both sides use: 640x480 rgb8, as src/cli/bench/codec.rs makes it. */
static selfother_image_t make_image(void)
{
    selfother_image_t img;
    memset(&img, 0, sizeof(img));
    img.header.utime = 1700000000000000LL;
    img.header.seq = 42;
    img.header.source = "camera";
    img.width = 640;
    img.height = 480;
    img.row_stride = 640 * 3;
    img.encoding = "rgb8";
    img.size = 640 * 480 * 3;
    img.data = malloc((size_t)img.size);
    if (!img.data)
        die("out of memory");
    for (int i = 0; i < img.size; i++)
        img.data[i] = (uint8_t)(i * 31 + 7);
    return img;
}

/* One ping: stamp message `seq` with the send time and publish it. */
typedef void (*publish_fn)(void *ctx, long seq);

/* Publishes warmup + count pings one at a time, each after the previous arrived (or timed out),
 * then prints the latencies of the last `count` and how many were lost. */
static void latency_loop(shared_t *s, long count, long warmup, publish_fn publish, void *ctx)
{
    int64_t *lat = malloc(sizeof(int64_t) * (size_t)(count > 0 ? count : 1));
    if (!lat)
        die("out of memory");
    long n = 0, lost = 0;
    for (long i = 0; i < warmup + count; i++) {
        publish(ctx, i);
        int64_t deadline = now_ns() + LAT_TIMEOUT_NS;
        pthread_mutex_lock(&s->mu);
        int ok = 1;
        while (s->last_seq != i && ok)
            ok = wait_until(s, deadline);
        int64_t l = s->last_latency_ns;
        pthread_mutex_unlock(&s->mu);
        if (!ok) {
            if (i >= warmup)
                lost++;
        } else if (i >= warmup) {
            lat[n++] = l;
        }
    }
    printf("latency_ns");
    for (long i = 0; i < n; i++)
        printf(" %lld", (long long)lat[i]);
    printf("\nlost %ld\n", lost);
    free(lat);
}

typedef struct {
    lcm_t *lcm;
    uint8_t *buf;
    unsigned int size;
} raw_ping_t;

static void raw_publish(void *ctx, long seq)
{
    raw_ping_t *p = ctx;
    put_u64(p->buf + 8, (uint64_t)seq);
    put_u64(p->buf + 16, (uint64_t)now_ns());
    if (lcm_publish(p->lcm, LAT_CHANNEL, p->buf, p->size) != 0)
        die("lcm_publish failed");
}

typedef struct {
    lcm_t *lcm;
    selfother_image_t *img;
} typed_ping_t;

static void typed_publish(void *ctx, long seq)
{
    typed_ping_t *p = ctx;
    p->img->header.seq = seq;
    p->img->header.utime = now_ns();
    if (selfother_image_t_publish(p->lcm, TYPED_CHANNEL, p->img) != 0)
        die("selfother_image_t_publish failed");
}

static int run_latency(const char *url, long size, long count, long warmup)
{
    uint64_t tag = ((uint64_t)getpid() << 32) ^ (uint64_t)size ^ 0x4c41540000000000ULL;
    lcm_t *lcm = open_lcm(url);
    shared_t s;
    shared_init(&s, lcm, tag);
    lcm_subscription_t *sub = lcm_subscribe(lcm, LAT_CHANNEL, on_latency, &s);
    if (!sub)
        die("lcm_subscribe failed");
    pthread_t th;
    start(&s, &th);
    raw_ping_t ping = {lcm, payload(size, tag), (unsigned int)size};
    latency_loop(&s, count, warmup, raw_publish, &ping);
    finish(&s, th);
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    free(ping.buf);
    return 0;
}

/* The typed run's tag, in header.source: "bench-PID". */
static char typed_source[32];

static void on_typed(const lcm_recv_buf_t *rbuf, const char *channel,
                     const selfother_image_t *msg, void *user)
{
    int64_t t = now_ns();
    shared_t *s = user;
    (void)rbuf;
    (void)channel;
    if (strcmp(msg->header.source, typed_source) != 0)
        return;
    pthread_mutex_lock(&s->mu);
    s->last_seq = msg->header.seq;
    s->last_latency_ns = t - msg->header.utime;
    if (s->waiting)
        pthread_cond_signal(&s->cv);
    pthread_mutex_unlock(&s->mu);
}

/* As run_latency, for the image message as lcm-gen's C publishes and subscribes it (encoding
 * and decoding inside the measured time): send time in header.utime, sequence number in
 * header.seq, tag in header.source. */
static int run_typed_latency(const char *url, long count, long warmup)
{
    snprintf(typed_source, sizeof(typed_source), "bench-%ld", (long)getpid());
    lcm_t *lcm = open_lcm(url);
    shared_t s;
    shared_init(&s, lcm, 0);
    selfother_image_t_subscription_t *sub =
        selfother_image_t_subscribe(lcm, TYPED_CHANNEL, on_typed, &s);
    if (!sub)
        die("selfother_image_t_subscribe failed");
    pthread_t th;
    start(&s, &th);
    selfother_image_t img = make_image();
    img.header.source = typed_source;
    typed_ping_t ping = {lcm, &img};
    latency_loop(&s, count, warmup, typed_publish, &ping);
    finish(&s, th);
    selfother_image_t_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    free(img.data);
    return 0;
}

static int run_throughput(const char *url, long size, long count, long window)
{
    if (window < 1)
        die("WINDOW must be at least 1");
    uint64_t tag = ((uint64_t)getpid() << 32) ^ (uint64_t)size ^ 0x5450555400000000ULL;
    lcm_t *lcm = open_lcm(url);
    shared_t s;
    shared_init(&s, lcm, tag);
    lcm_subscription_t *sub = lcm_subscribe(lcm, TPUT_CHANNEL, on_throughput, &s);
    if (!sub)
        die("lcm_subscribe failed");
    pthread_t th;
    start(&s, &th);
    uint8_t *buf = payload(size, tag);
    int64_t floor = 0; /* messages below this sequence number count as done (lost or not) */
    int64_t t0 = now_ns();
    for (long seq = 0; seq < count; seq++) {
        pthread_mutex_lock(&s.mu);
        for (;;) {
            int64_t done = s.next_expected > floor ? s.next_expected : floor;
            if (seq - done < window)
                break;
            if (!wait_until(&s, now_ns() + WINDOW_TIMEOUT_NS))
                floor = seq;
        }
        pthread_mutex_unlock(&s.mu);
        put_u64(buf + 8, (uint64_t)seq);
        put_u64(buf + 16, (uint64_t)now_ns());
        if (lcm_publish(lcm, TPUT_CHANNEL, buf, (unsigned int)size) != 0)
            die("lcm_publish failed");
    }
    pthread_mutex_lock(&s.mu);
    while (s.next_expected < count) {
        if (!wait_until(&s, now_ns() + DRAIN_TIMEOUT_NS))
            break;
    }
    int64_t received = s.received;
    int64_t elapsed = s.last_recv_ns - t0;
    pthread_mutex_unlock(&s.mu);
    finish(&s, th);
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    printf("sent %ld\nreceived %lld\nelapsed_ns %lld\n", count, (long long)received,
           (long long)(received > 0 ? elapsed : 0));
    free(buf);
    return 0;
}

/* FNV-1a, 64 bit: lets the harness check that C and Rust encode the same bytes. */
static uint64_t fnv1a(const uint8_t *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

/* Keeps results alive so the compiler cannot drop the work. */
static volatile uint8_t sink;

static int run_codec(long image_iters, long small_iters)
{
    selfother_image_t img = make_image();

    int isz = selfother_image_t_encoded_size(&img);
    uint8_t *encoded = malloc((size_t)isz);
    if (!encoded || selfother_image_t_encode(encoded, 0, isz, &img) != isz)
        die("image encode failed");

    /* Encode as selfother_image_t_publish does it: size, malloc, encode, free. */
    int64_t t0 = now_ns();
    for (long i = 0; i < image_iters; i++) {
        int sz = selfother_image_t_encoded_size(&img);
        uint8_t *buf = malloc((size_t)sz);
        if (!buf || selfother_image_t_encode(buf, 0, sz, &img) != sz)
            die("image encode failed");
        sink = buf[sz - 1];
        free(buf);
    }
    int64_t enc = now_ns() - t0;

    /* Decode as a subscriber's handler does it: decode (mallocs the data), cleanup. */
    t0 = now_ns();
    for (long i = 0; i < image_iters; i++) {
        selfother_image_t out;
        if (selfother_image_t_decode(encoded, 0, isz, &out) != isz)
            die("image decode failed");
        sink = out.data[out.size - 1];
        selfother_image_t_decode_cleanup(&out);
    }
    int64_t dec = now_ns() - t0;

    selfother_contingency_t c;
    memset(&c, 0, sizeof(c));
    c.header.utime = 1700000000000000LL;
    c.header.seq = 42;
    c.header.source = "contingency";
    c.features_utime = 1699999999966667LL;
    c.logit = 1.25;
    c.p_contingent = 0.777299861175238;
    int csz = selfother_contingency_t_encoded_size(&c);
    uint8_t *cenc = malloc((size_t)csz);
    if (!cenc || selfother_contingency_t_encode(cenc, 0, csz, &c) != csz)
        die("contingency encode failed");

    t0 = now_ns();
    for (long i = 0; i < small_iters; i++) {
        int sz = selfother_contingency_t_encoded_size(&c);
        uint8_t *buf = malloc((size_t)sz);
        if (!buf || selfother_contingency_t_encode(buf, 0, sz, &c) != sz)
            die("contingency encode failed");
        sink = buf[sz - 1];
        free(buf);
    }
    int64_t senc = now_ns() - t0;

    t0 = now_ns();
    for (long i = 0; i < small_iters; i++) {
        selfother_contingency_t out;
        if (selfother_contingency_t_decode(cenc, 0, csz, &out) != csz)
            die("contingency decode failed");
        sink = (uint8_t)out.header.source[0];
        selfother_contingency_t_decode_cleanup(&out);
    }
    int64_t sdec = now_ns() - t0;

    printf("image_bytes %d\nimage_fnv1a %016llx\nimage_encode_ns %lld\nimage_decode_ns %lld\n",
           isz, (unsigned long long)fnv1a(encoded, (size_t)isz), (long long)enc, (long long)dec);
    printf("small_bytes %d\nsmall_fnv1a %016llx\nsmall_encode_ns %lld\nsmall_decode_ns %lld\n",
           csz, (unsigned long long)fnv1a(cenc, (size_t)csz), (long long)senc, (long long)sdec);
    free(cenc);
    free(encoded);
    free(img.data);
    return 0;
}

static void usage(void)
{
    fprintf(stderr,
            "usage: lcm_peer latency URL SIZE COUNT WARMUP\n"
            "       lcm_peer typed-latency URL COUNT WARMUP\n"
            "       lcm_peer throughput URL SIZE COUNT WINDOW\n"
            "       lcm_peer codec IMAGE_ITERS SMALL_ITERS\n");
    exit(2);
}

int main(int argc, char **argv)
{
    if (argc < 2)
        usage();
    if (strcmp(argv[1], "latency") == 0 && argc == 6)
        return run_latency(argv[2], parse_long(argv[3], "SIZE"), parse_long(argv[4], "COUNT"),
                           parse_long(argv[5], "WARMUP"));
    if (strcmp(argv[1], "typed-latency") == 0 && argc == 5)
        return run_typed_latency(argv[2], parse_long(argv[3], "COUNT"),
                                 parse_long(argv[4], "WARMUP"));
    if (strcmp(argv[1], "throughput") == 0 && argc == 6)
        return run_throughput(argv[2], parse_long(argv[3], "SIZE"), parse_long(argv[4], "COUNT"),
                              parse_long(argv[5], "WINDOW"));
    if (strcmp(argv[1], "codec") == 0 && argc == 4)
        return run_codec(parse_long(argv[2], "IMAGE_ITERS"), parse_long(argv[3], "SMALL_ITERS"));
    usage();
    return 2;
}
