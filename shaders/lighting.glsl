// Fixed-function OpenGL lighting with the course's conventions: a global ambient (1, 1, 1)
// multiplies the material's ambient, no attenuation, infinite viewer (half vector with
// (0, 0, 1)), spot exponent 0. Each light has its own diffuse, specular and ambient colour
// (the XML's <diffuse>/<specular>/<ambient> or r g b; default white, white and black, so a
// light without colours adds exactly what it added before lights had colours).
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

void add_light(inout vec3 color, vec3 N, vec3 L, Light light, vec3 diffuse, vec3 specular,
               float shininess, bool shiny) {
    float nl = dot(N, L);
    if (nl > 0.0) {
        color += nl * light.diffuse.rgb * diffuse;
        if (shiny) {
            float nh = max(dot(N, normalize(L + vec3(0.0, 0.0, 1.0))), 0.0);
            color += (shininess > 0.0 ? pow(nh, shininess) : 1.0) * light.specular.rgb
                      * specular;
        }
    }
}

// ``ambient`` is the material's: a spot light's own ambient reaches only inside its cone.
vec3 shade(vec3 P, vec3 N, vec3 base, vec3 ambient, vec3 diffuse, vec3 specular,
           float shininess) {
    vec3 color = base;
    bool shiny = any(greaterThan(specular, vec3(0.0)));
    uint i = 0u;
    for (uint k = 0u; k < DIRECTIONAL_COUNT; ++k, ++i) {
        add_light(color, N, lights[i].position.xyz, lights[i], diffuse, specular, shininess,
                  shiny);
    }
    for (uint k = 0u; k < POINT_COUNT; ++k, ++i) {
        add_light(color, N, normalize(lights[i].position.xyz - P), lights[i], diffuse,
                  specular, shininess, shiny);
    }
    for (uint k = 0u; k < SPOT_COUNT; ++k, ++i) {
        vec3 L = normalize(lights[i].position.xyz - P);
        // Outside the cone nothing: a hard edge, as with exponent 0.
        if (dot(-L, lights[i].direction.xyz) >= lights[i].direction.w) {
            color += lights[i].ambient.rgb * ambient;
            add_light(color, N, L, lights[i], diffuse, specular, shininess, shiny);
        }
    }
    return color;
}

// Directional and point lights shine everywhere alike (no attenuation), so their ambient
// terms are summed here once per vertex instead of per fragment.
vec3 unlit_part(Material m) {
    vec3 ambient = frame.global_ambient.rgb;
    for (uint i = 0u; i < DIRECTIONAL_COUNT + POINT_COUNT; ++i) {
        ambient += lights[i].ambient.rgb;
    }
    return m.emissive.rgb + ambient * m.ambient.rgb;
}
