/* FMI 2.0 co-simulation front of a pythonfmu FMU (linux64), built by fmi_shim.py.
 *
 * Every fmi2 function is forwarded to pythonfmu's library, carried beside this one as
 * INNER_NAME and loaded on the first fmi2Instantiate from this library's own folder
 * (dladdr), with RTLD_LOCAL.  pythonfmu 0.7 answers every Python exception with
 * fmi2Fatal and has no way to answer fmi2Error; here the Python slave sets the status
 * of the call in progress with STATUS_FUNCTION (drillcosim_fmi_status, through
 * ctypes), and the worse of that status and pythonfmu's own is the answer.  The pending
 * status is thread-local: an instance's calls, the slave's Python code included, run in
 * the caller's thread, and a master may step several FMUs from a thread pool.  A hot
 * call costs the forwarded call and one thread-local read.
 *
 * pythonfmu answers fmi2Fatal after releasing its Python objects, and its
 * fmi2FreeInstance would release them again (PySlaveInstance::handle_py_exception,
 * then its destructor).  So after a forwarded fmi2Fatal nothing more reaches that
 * instance: fmi2FreeInstance frees only this front (pythonfmu's small C++ object is
 * left), any other call answers fmi2Fatal with a log message (FMI 2.0 sec. 2.1.3
 * allows no call after fmi2Fatal; it must not crash the host all the same).
 *
 * The exchange of a macro step (fmi2GetReal / fmi2GetInteger of outputs, fmi2SetReal of
 * inputs) is answered here, without pythonfmu and the interpreter, when the slave has
 * handed its exchange table to the front (EXCHANGE_FUNCTION, from its __init__, which
 * pythonfmu runs inside fmi2Instantiate and fmi2Reset): the slave's state flags, its
 * output and input arrays and, per value reference, the index of a Real output, an
 * Integer output or a Real input.  The table lives in the slave, which keeps it current
 * (drillcosim.fmus.common.fmi.SteppedSlave._share).  The front takes a call only when
 * the slave's own hot path would answer it (the state allows it, every reference is of
 * that kind, for fmi2GetInteger every value a whole number in range, for fmi2SetReal every
 * value finite); anything else is forwarded, so refusals, logs and the inputs' finiteness
 * check stay the slave's.  A pending status (STATUS_FUNCTION) is answered as for a
 * forwarded call. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#if !defined INNER_NAME || !defined STATUS_FUNCTION
#error "define INNER_NAME (pythonfmu's library beside this one) and STATUS_FUNCTION"
#endif
#ifndef EXCHANGE_FUNCTION
#define EXCHANGE_FUNCTION drillcosim_fmi_exchange
#endif

#define EXPORT __attribute__((visibility("default")))

/* The forwarded functions: X(name without the fmi2 prefix). */
#define INNER_FUNCTIONS(X) \
    X(SetDebugLogging) X(Instantiate) X(FreeInstance) X(SetupExperiment) \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset) \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) \
    X(SetReal) X(SetInteger) X(SetBoolean) X(SetString) \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize) \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative) \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) \
    X(GetStatus) X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

#define MEMBER(n) fmi2##n##TYPE *n;
static struct { INNER_FUNCTIONS(MEMBER) } inner;

static char folder[PATH_MAX];      /* this library's folder, with a trailing '/' */
static void *inner_handle;
static char load_error[PATH_MAX + 256];
static pthread_once_t load_once = PTHREAD_ONCE_INIT;

static __thread int pending;       /* the slave's status of the call in progress + 1; 0: none */

/* The slave's exchange table (drillcosim.fmus.common.fmi._Exchange, the same layout). */
typedef struct {
    int32_t readable;              /* outputs may be read (the slave's state) */
    int32_t settable;              /* inputs may be set */
    int32_t n;                     /* the tables cover value references 0 .. n-1 */
    int32_t unused;
    const double *y;               /* the slave's outputs; NULL: forward every get */
    double *u;                     /* the slave's inputs */
    const int32_t *real_out;       /* value reference -> index in y of a Real output, else -1 */
    const int32_t *integer_out;    /* ... of an Integer output, else -1 */
    const int32_t *real_in;        /* ... index in u of a Real input, else -1 */
} Exchange;

typedef struct {
    fmi2Component inner;
    const Exchange *exchange;      /* the slave's table, NULL: forward every call */
    int fatal;                     /* fmi2Fatal was answered: nothing more is forwarded */
    int released;                  /* pythonfmu answered it: its objects are released */
    int logging_on;                /* the host's loggingOn / fmi2SetDebugLogging */
    fmi2CallbackFunctions cb;      /* the host's callbacks */
    fmi2CallbackFunctions inner_cb; /* given to pythonfmu: the host's, logger = filter_log */
    char *name;
} Front;

__attribute__((constructor)) static void locate(void)
{
    /* here, not at the first fmi2Instantiate: the host may load us by a relative path */
    Dl_info info;
    char *slash;
    if (dladdr((void *)&locate, &info) && info.dli_fname && realpath(info.dli_fname, folder)
        && (slash = strrchr(folder, '/')) != NULL)
        slash[1] = '\0';
    else
        folder[0] = '\0';
}

__attribute__((destructor)) static void unload(void)
{
    if (inner_handle) dlclose(inner_handle);   /* unloading the FMU unloads pythonfmu's library */
}

static void load(void)
{
    char path[PATH_MAX];
    const char *missing = NULL;
    if (!folder[0]) {
        snprintf(load_error, sizeof load_error, "cannot find the folder of the FMU's library");
        return;
    }
    if (snprintf(path, sizeof path, "%s%s", folder, INNER_NAME) >= (int)sizeof path) {
        snprintf(load_error, sizeof load_error, "path too long: %s%s", folder, INNER_NAME);
        return;
    }
    void *handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        snprintf(load_error, sizeof load_error, "cannot load pythonfmu's library: %s", dlerror());
        return;
    }
#define RESOLVE(n) \
    if (!(*(void **)&inner.n = dlsym(handle, "fmi2" #n))) missing = "fmi2" #n;
    INNER_FUNCTIONS(RESOLVE)
    if (missing) {
        snprintf(load_error, sizeof load_error, "%s has no function %s", path, missing);
        dlclose(handle);
        return;
    }
    inner_handle = handle;
}

/* The logger's message is a printf format: '%' doubled. */
static void say(const fmi2CallbackFunctions *cb, fmi2String name, fmi2Status status,
                const char *message)
{
    char text[2 * sizeof load_error];
    size_t n = 0;
    if (!cb || !cb->logger) return;
    for (; *message && n + 2 < sizeof text; message++) {
        if (*message == '%') text[n++] = '%';
        text[n++] = *message;
    }
    text[n] = '\0';
    cb->logger(cb->componentEnvironment, name, status, "logStatusFatal", text);
}

/* pythonfmu calls the logger only while debug logging is on, so a host that instantiates
 * with loggingOn = fmi2False would never learn why a call failed (a missing host package,
 * a refused step).  pythonfmu is instantiated with logging on and this filter, its logger,
 * passes to the host warnings and worse always (as FMI 2.0 FMUs customarily do) and other
 * messages only while the host asked for logging.  pythonfmu passes each message as a
 * format without arguments ('%' doubled by the slave), so it is forwarded unchanged. */
static void filter_log(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                       fmi2String category, fmi2String message, ...)
{
    Front *f = env;
    if (f->cb.logger && (f->logging_on || status != fmi2OK))
        f->cb.logger(f->cb.componentEnvironment, name, status, category, message);
}

__attribute__((noinline, cold)) static fmi2Status after_fatal(Front *f, const char *call)
{
    char message[256];
    snprintf(message, sizeof message, "%s: %s refused: the instance answered fmi2Fatal; "
             "only fmi2FreeInstance may follow", f->name, call);
    say(&f->cb, f->name, fmi2Fatal, message);
    return fmi2Fatal;
}

__attribute__((noinline, cold)) static fmi2Status settle_rare(Front *f, fmi2Status forwarded, int p)
{
    fmi2Status status = forwarded;
    pending = 0;
    if (p - 1 > (int)status) status = (fmi2Status)(p - 1);
    if (forwarded == fmi2Fatal) f->released = 1;
    if (status == fmi2Fatal) f->fatal = 1;
    return status;
}

/* The answer to a forwarded call: pythonfmu's status, or the slave's if that is worse. */
static inline fmi2Status settle(Front *f, fmi2Status forwarded)
{
    int p = pending;
    if (__builtin_expect(p == 0 && forwarded != fmi2Fatal, 1)) return forwarded;
    return settle_rare(f, forwarded, p);
}

static __thread void *binding;     /* the Front whose slave is being created, NULL: none */

/* Hand the front of the instance being created (fmi2Instantiate, fmi2Reset) the slave's
 * exchange table x of `size` bytes; 1 if taken, 0 if no instance is being created here or
 * the layout differs (then every call is forwarded). */
EXPORT int EXCHANGE_FUNCTION(const Exchange *x, size_t size)
{
    Front *f = binding;
    if (!f || size != sizeof *x) return 0;
    f->exchange = x;
    return 1;
}

/* Set (0 fmi2OK .. 4 fmi2Fatal) or, for any other value, clear the status of the call in
 * progress on this thread; returns the previous one (-1: none). */
EXPORT int STATUS_FUNCTION(int status)
{
    int previous = pending - 1;
    pending = (status >= fmi2OK && status <= fmi2Fatal) ? status + 1 : 0;
    return previous;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    pthread_once(&load_once, load);
    if (!inner_handle) {
        say(cb, name, fmi2Fatal, load_error);
        return NULL;
    }
    Front *f = calloc(1, sizeof *f);
    char *copy = strdup(name ? name : "");
    fmi2Component c = NULL;
    if (f && copy && cb) {
        f->cb = f->inner_cb = *cb;
        f->inner_cb.logger = filter_log;
        f->inner_cb.componentEnvironment = f;
        f->logging_on = loggingOn;
        f->name = copy;
        binding = f;
        c = inner.Instantiate(name, type, guid, resources, &f->inner_cb, visible, fmi2True);
        binding = NULL;
    }
    pending = 0;
    if (!c) {
        free(copy);
        free(f);
        return NULL;
    }
    f->inner = c;
    return f;
}

void fmi2FreeInstance(fmi2Component c)
{
    Front *f = c;
    if (!f) return;
    if (!f->released) inner.FreeInstance(f->inner);
    pending = 0;
    free(f->name);
    free(f);
}

#define FORWARD(n, params, args) \
    fmi2Status fmi2##n params \
    { \
        Front *f = c; \
        if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2" #n); \
        return settle(f, inner.n args); \
    }

typedef const fmi2ValueReference *VRs;

/* pythonfmu's debug logging stays on (filter_log): only the host's flag changes. */
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    Front *f = c;
    if (f->fatal) return after_fatal(f, "fmi2SetDebugLogging");
    f->logging_on = on;
    return settle(f, inner.SetDebugLogging(f->inner, fmi2True, on ? n : 0, on ? cat : NULL));
}

FORWARD(SetupExperiment, (fmi2Component c, fmi2Boolean has_tol, fmi2Real tol, fmi2Real t0,
                          fmi2Boolean has_stop, fmi2Real stop),
        (f->inner, has_tol, tol, t0, has_stop, stop))
FORWARD(EnterInitializationMode, (fmi2Component c), (f->inner))
FORWARD(ExitInitializationMode, (fmi2Component c), (f->inner))
FORWARD(Terminate, (fmi2Component c), (f->inner))

/* pythonfmu's fmi2Reset creates a new slave, which hands over its own table. */
fmi2Status fmi2Reset(fmi2Component c)
{
    Front *f = c;
    if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2Reset");
    f->exchange = NULL;
    binding = f;
    fmi2Status status = inner.Reset(f->inner);
    binding = NULL;
    return settle(f, status);
}

fmi2Status fmi2GetReal(fmi2Component c, VRs vr, size_t n, fmi2Real v[])
{
    Front *f = c;
    if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2GetReal");
    const Exchange *x = f->exchange;
    size_t i = 0;
    if (x && x->readable && x->y) {
        for (; i < n; i++) {
            if (vr[i] >= (fmi2ValueReference)x->n || x->real_out[vr[i]] < 0) break;
            v[i] = x->y[x->real_out[vr[i]]];
        }
        if (i == n) return settle(f, fmi2OK);
    }
    return settle(f, inner.GetReal(f->inner, vr, n, v));
}

/* Integer outputs are whole floats in y; the slave's int() of one that is not a number or
 * out of range is its business (forwarded). */
fmi2Status fmi2GetInteger(fmi2Component c, VRs vr, size_t n, fmi2Integer v[])
{
    Front *f = c;
    if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2GetInteger");
    const Exchange *x = f->exchange;
    size_t i = 0;
    if (x && x->readable && x->y) {
        for (; i < n; i++) {
            if (vr[i] >= (fmi2ValueReference)x->n || x->integer_out[vr[i]] < 0) break;
            double value = x->y[x->integer_out[vr[i]]];
            if (!(value > INT_MIN - 1.0 && value < INT_MAX + 1.0)) break;
            v[i] = (fmi2Integer)value;
        }
        if (i == n) return settle(f, fmi2OK);
    }
    return settle(f, inner.GetInteger(f->inner, vr, n, v));
}
FORWARD(GetBoolean, (fmi2Component c, VRs vr, size_t n, fmi2Boolean v[]), (f->inner, vr, n, v))
FORWARD(GetString, (fmi2Component c, VRs vr, size_t n, fmi2String v[]), (f->inner, vr, n, v))

/* All values or none: every reference a Real input and every value finite, else forwarded
 * (the slave refuses, or marks its inputs for the check of its next doStep). */
fmi2Status fmi2SetReal(fmi2Component c, VRs vr, size_t n, const fmi2Real v[])
{
    Front *f = c;
    if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2SetReal");
    const Exchange *x = f->exchange;
    size_t i = 0;
    if (x && x->settable) {
        for (; i < n; i++)
            if (vr[i] >= (fmi2ValueReference)x->n || x->real_in[vr[i]] < 0 || !isfinite(v[i]))
                break;
        if (i == n) {
            for (i = 0; i < n; i++) x->u[x->real_in[vr[i]]] = v[i];
            return settle(f, fmi2OK);
        }
    }
    return settle(f, inner.SetReal(f->inner, vr, n, v));
}
FORWARD(SetInteger, (fmi2Component c, VRs vr, size_t n, const fmi2Integer v[]),
        (f->inner, vr, n, v))
FORWARD(SetBoolean, (fmi2Component c, VRs vr, size_t n, const fmi2Boolean v[]),
        (f->inner, vr, n, v))
FORWARD(SetString, (fmi2Component c, VRs vr, size_t n, const fmi2String v[]),
        (f->inner, vr, n, v))
FORWARD(SetFMUstate, (fmi2Component c, fmi2FMUstate s), (f->inner, s))

/* FMI 2.0 sec. 2.1.8: fmi2FreeFMUstate returns NULL in *s (pythonfmu leaves the pointer). */
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    Front *f = c;
    if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2FreeFMUstate");
    fmi2Status status = settle(f, inner.FreeFMUstate(f->inner, s));
    if (status <= fmi2Warning) *s = NULL;
    return status;
}

/* FMI 2.0 sec. 2.1.8: with *s != NULL (a state this instance handed out) the new state
 * replaces that one.  pythonfmu 0.7 overwrites the pointer and the old state would leak,
 * so it is freed first. */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    Front *f = c;
    if (__builtin_expect(f->fatal, 0)) return after_fatal(f, "fmi2GetFMUstate");
    if (*s) {
        fmi2Status freed = fmi2FreeFMUstate(c, s);
        if (freed > fmi2Warning) return freed;
    }
    return settle(f, inner.GetFMUstate(f->inner, s));
}
FORWARD(SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *size),
        (f->inner, s, size))
FORWARD(SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size),
        (f->inner, s, b, size))
FORWARD(DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s),
        (f->inner, b, size, s))
FORWARD(GetDirectionalDerivative, (fmi2Component c, VRs unknown, size_t n_unknown, VRs known,
                                   size_t n_known, const fmi2Real dv_known[], fmi2Real dv[]),
        (f->inner, unknown, n_unknown, known, n_known, dv_known, dv))
FORWARD(SetRealInputDerivatives, (fmi2Component c, VRs vr, size_t n, const fmi2Integer order[],
                                  const fmi2Real v[]),
        (f->inner, vr, n, order, v))
FORWARD(GetRealOutputDerivatives, (fmi2Component c, VRs vr, size_t n, const fmi2Integer order[],
                                   fmi2Real v[]),
        (f->inner, vr, n, order, v))
FORWARD(DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior),
        (f->inner, t, h, no_prior))
FORWARD(CancelStep, (fmi2Component c), (f->inner))
FORWARD(GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *v), (f->inner, s, v))
FORWARD(GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *v), (f->inner, s, v))
FORWARD(GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *v),
        (f->inner, s, v))
FORWARD(GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v),
        (f->inner, s, v))
FORWARD(GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *v),
        (f->inner, s, v))
