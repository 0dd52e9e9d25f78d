// Fixed-function OpenGL lighting with the course's conventions: a global ambient (1, 1, 1)
// multiplies the material's ambient, infinite viewer (half vector with (0, 0, 1)). Each
// light has its own diffuse, specular and ambient colour (the XML's <diffuse>/<specular>/
// <ambient> or r g b; default white, white and black, so a light without colours adds
// exactly what it added before lights had colours).
//
// Attenuation and the spot exponent (the XML's constant, linear, quadratic, exponent) are
// OpenGL's: a point or spot light's ambient, diffuse and specular terms are multiplied by
// 1 / (constant + linear d + quadratic d^2) and a spot's by max(-L . D, 0)^exponent. Only
// scenes with such a light compile them in (ATTENUATED): the others run the very code they
// ran before, the course's no attenuation and exponent 0, and draw the same bytes.
//
// ``base`` is the part no light position changes: emissive + (global ambient + the
// ambient of every directional and point light) * material ambient (unlit_part).
//
// The scene's lights come sorted by kind (directional, point, spot) and their counts are
// fixed when the pipeline is made, so each loop has a known length and no per-light
// branch on the kind. With the per-material skip of the specular term this made
// per-fragment lighting of test_4_6 about 1.6x faster on lavapipe.
layout(constant_id = 0) const uint DIRECTIONAL_COUNT = 0u;
layout(constant_id = 1) const uint POINT_COUNT = 0u;
layout(constant_id = 2) const uint SPOT_COUNT = 0u;
layout(constant_id = 5) const bool ATTENUATED = false;
// False for pipelines whose materials all have no specular colour (most course scenes):
// the half vector and pow are then not compiled in. lavapipe runs both sides of a branch
// on its SIMD lanes, so a per-fragment test alone did not save them.
layout(constant_id = 6) const bool SPECULAR = true;

// ``H`` is the half vector between L and the infinite viewer's (0, 0, 1).
void add_light(inout vec3 color, vec3 N, vec3 L, vec3 H, Light light, vec3 diffuse,
               vec3 specular, float shininess, bool shiny) {
    float nl = dot(N, L);
    if (nl > 0.0) {
        color += nl * light.diffuse.rgb * diffuse;
        if (shiny) {
            float nh = max(dot(N, H), 0.0);
            color += (shininess > 0.0 ? pow(nh, shininess) : 1.0) * light.specular.rgb
                      * specular;
        }
    }
}

// OpenGL's attenuation of a positional light at eye-space point P, times the spot factor
// (``spot``: max(-L . D, 0), or 1 for a point light).
float fade(Light light, vec3 P, float spot) {
    vec3 k = light.attenuation.xyz;
    float d = length(light.position.xyz - P);
    float s = light.attenuation.w > 0.0 ? pow(max(spot, 0.0), light.attenuation.w) : 1.0;
    return s / (k.x + (k.y + k.z * d) * d);
}

// ``ambient`` is the material's: a spot light's own ambient reaches only inside its cone.
vec3 shade(vec3 P, vec3 N, vec3 base, vec3 ambient, vec3 diffuse, vec3 specular,
           float shininess) {
    vec3 color = base;
    bool shiny = SPECULAR && any(greaterThan(specular, vec3(0.0)));
    uint i = 0u;
    // A directional light's half vector is the same everywhere: the CPU puts it in the
    // light's direction (lights.py), so no fragment normalises it.
    for (uint k = 0u; k < DIRECTIONAL_COUNT; ++k, ++i) {
        add_light(color, N, lights[i].position.xyz, lights[i].direction.xyz, lights[i],
                  diffuse, specular, shininess, shiny);
    }
    for (uint k = 0u; k < POINT_COUNT; ++k, ++i) {
        vec3 L = normalize(lights[i].position.xyz - P);
        vec3 H = normalize(L + vec3(0.0, 0.0, 1.0));   // compiled out without SPECULAR
        if (ATTENUATED) {
            vec3 own = lights[i].ambient.rgb * ambient;
            add_light(own, N, L, H, lights[i], diffuse, specular, shininess, shiny);
            color += fade(lights[i], P, 1.0) * own;
        } else {
            add_light(color, N, L, H, lights[i], diffuse, specular, shininess, shiny);
        }
    }
    for (uint k = 0u; k < SPOT_COUNT; ++k, ++i) {
        vec3 L = normalize(lights[i].position.xyz - P);
        vec3 H = normalize(L + vec3(0.0, 0.0, 1.0));
        // Outside the cone nothing: a hard edge, as with exponent 0.
        float spot = dot(-L, lights[i].direction.xyz);
        if (spot >= lights[i].direction.w) {
            if (ATTENUATED) {
                vec3 own = lights[i].ambient.rgb * ambient;
                add_light(own, N, L, H, lights[i], diffuse, specular, shininess, shiny);
                color += fade(lights[i], P, spot) * own;
            } else {
                color += lights[i].ambient.rgb * ambient;
                add_light(color, N, L, H, lights[i], diffuse, specular, shininess, shiny);
            }
        }
    }
    return color;
}

// Directional and point lights shine everywhere alike (without attenuation), so their
// ambient terms are summed here once per vertex instead of per fragment (attenuated point
// lights add theirs in shade).
vec3 unlit_part(Material m) {
    vec3 ambient = frame.global_ambient.rgb;
    for (uint i = 0u; i < DIRECTIONAL_COUNT + (ATTENUATED ? 0u : POINT_COUNT); ++i) {
        ambient += lights[i].ambient.rgb;
    }
    return m.emissive.rgb + ambient * m.ambient.rgb;
}
