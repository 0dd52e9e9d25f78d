// Fixed-function OpenGL lighting with the course's conventions: lights have white diffuse
// and specular and no ambient term, a global ambient multiplies the material's ambient,
// no attenuation, infinite viewer (half vector with (0, 0, 1)), spot exponent 0.
//
// ``base`` is the part no light changes: emissive + global ambient * material ambient.
//
// The scene's lights come sorted by kind (directional, point, spot) and their counts are
// fixed when the pipeline is made, so each loop has a known length and no per-light
// branch on the kind. With the per-material skip of the specular term this made
// per-fragment lighting of test_4_6 about 1.6x faster on lavapipe.
layout(constant_id = 0) const uint DIRECTIONAL_COUNT = 0u;
layout(constant_id = 1) const uint POINT_COUNT = 0u;
layout(constant_id = 2) const uint SPOT_COUNT = 0u;

void add_light(inout vec3 colour, vec3 N, vec3 L, vec3 diffuse, vec3 specular,
               float shininess, bool shiny) {
    float nl = dot(N, L);
    if (nl > 0.0) {
        colour += nl * diffuse;
        if (shiny) {
            float nh = max(dot(N, normalize(L + vec3(0.0, 0.0, 1.0))), 0.0);
            colour += (shininess > 0.0 ? pow(nh, shininess) : 1.0) * specular;
        }
    }
}

vec3 shade(vec3 P, vec3 N, vec3 base, vec3 diffuse, vec3 specular, float shininess) {
    vec3 colour = base;
    bool shiny = any(greaterThan(specular, vec3(0.0)));
    uint i = 0u;
    for (uint k = 0u; k < DIRECTIONAL_COUNT; ++k, ++i) {
        add_light(colour, N, lights[i].position.xyz, diffuse, specular, shininess, shiny);
    }
    for (uint k = 0u; k < POINT_COUNT; ++k, ++i) {
        add_light(colour, N, normalize(lights[i].position.xyz - P), diffuse, specular,
                  shininess, shiny);
    }
    for (uint k = 0u; k < SPOT_COUNT; ++k, ++i) {
        vec3 L = normalize(lights[i].position.xyz - P);
        // Outside the cone nothing: a hard edge, as with exponent 0.
        if (dot(-L, lights[i].direction.xyz) >= lights[i].direction.w) {
            add_light(colour, N, L, diffuse, specular, shininess, shiny);
        }
    }
    return colour;
}

vec3 unlit_part(Material m) {
    return m.emissive.rgb + frame.global_ambient.rgb * m.ambient.rgb;
}
