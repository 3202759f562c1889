/* Toy FMU for fault injection: the first doStep starting at t >= t_fault answers
 * with the status given by the parameter `status` (2 fmi2Discard, 3 fmi2Error,
 * 4 fmi2Fatal) and a log message naming it.  A Python FMU cannot answer fmi2Error
 * (pythonfmu 0.7 has no such path), hence C.  Output y is the end time of the last
 * completed step, u_last the input u of that step.
 *
 * It also checks its master against FMI 2.0 (sec. 4.2.4): after fmi2Error only
 * fmi2Get*, fmi2Reset and fmi2FreeInstance may be called, after fmi2Fatal nothing;
 * any other call prints the violation on stderr and aborts the process. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { VR_T_FAULT, VR_STATUS, VR_U, VR_Y, VR_U_LAST, N_VR };

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Real t_fault, u, y, u_last;
    fmi2Integer status;
    fmi2Status last;   /* fmi2Error or fmi2Fatal once injected */
} Toy;

static void say(Toy *c, fmi2Status s, const char *message) {
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, s, "logAll", message);
}

static void reset(Toy *c) {
    c->t_fault = 1.0;
    c->status = fmi2Discard;
    c->u = c->y = c->u_last = 0.0;
    c->last = fmi2OK;
}

/* Abort on a call the master may not make after an injected fmi2Error / fmi2Fatal. */
static void check(Toy *c, const char *call, int allowed_after_error) {
    if (c->last == fmi2Fatal || (c->last == fmi2Error && !allowed_after_error)) {
        fprintf(stderr, "toy_fault: %s called after fmi2%s\n", call,
                c->last == fmi2Fatal ? "Fatal" : "Error");
        fflush(stderr);
        abort();
    }
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Toy *c = calloc(1, sizeof(Toy));
    (void)type; (void)guid; (void)resources; (void)visible; (void)logging;
    if (!c) return NULL;
    c->cb = *cb;
    strncpy(c->name, name ? name : "", sizeof(c->name) - 1);
    reset(c);
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    check(c, "fmi2FreeInstance", 1);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)on; (void)n; (void)cat;
    check(c, "fmi2SetDebugLogging", 0);
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)start; (void)stop_defined; (void)stop;
    check(c, "fmi2SetupExperiment", 0);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    check(c, "fmi2EnterInitializationMode", 0);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    check(c, "fmi2ExitInitializationMode", 0);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    check(c, "fmi2Terminate", 0);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    check(c, "fmi2Reset", 1);
    reset(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Toy *t = c;
    check(c, "fmi2GetReal", 1);
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_T_FAULT: v[i] = t->t_fault; break;
            case VR_U: v[i] = t->u; break;
            case VR_Y: v[i] = t->y; break;
            case VR_U_LAST: v[i] = t->u_last; break;
            default: say(t, fmi2Error, "fmi2GetReal: not a Real"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Toy *t = c;
    check(c, "fmi2GetInteger", 1);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_STATUS) { say(t, fmi2Error, "fmi2GetInteger: not an Integer"); return fmi2Error; }
        v[i] = t->status;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v;
    check(c, "fmi2GetBoolean", 1);
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    check(c, "fmi2GetString", 1);
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Toy *t = c;
    check(c, "fmi2SetReal", 0);
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_T_FAULT: t->t_fault = v[i]; break;
            case VR_U: t->u = v[i]; break;
            default: say(t, fmi2Error, "fmi2SetReal: not a settable Real"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Toy *t = c;
    check(c, "fmi2SetInteger", 0);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_STATUS || v[i] < fmi2Discard || v[i] > fmi2Fatal) {
            say(t, fmi2Error, "fmi2SetInteger: status must be 2, 3 or 4");
            return fmi2Error;
        }
        t->status = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    check(c, "fmi2SetBoolean", 0);
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    check(c, "fmi2SetString", 0);
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_state) {
    Toy *toy = c;
    char message[200];
    (void)no_set_state;
    check(c, "fmi2DoStep", 0);
    if (t >= toy->t_fault) {
        static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal"};
        snprintf(message, sizeof message, "injected fmi2%s at t = %.17g s (t_fault = %.17g s)",
                 names[toy->status], t, toy->t_fault);
        say(toy, toy->status, message);
        if (toy->status >= fmi2Error) toy->last = toy->status;
        return toy->status;
    }
    toy->y = t + h;
    toy->u_last = toy->u;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

/* Not supported (canGetAndSetFMUstate = false, no directional derivatives). */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)c; (void)s; (void)n;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)c; (void)b; (void)n; (void)s;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
